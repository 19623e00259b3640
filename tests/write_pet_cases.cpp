// `write_pet_cases DIR`: every PET vendor case of tests/pet_vendor_cases.h as
// a series in DIR/<case>, and DIR/cases.txt naming each with its line, so
// that `closeup series DIR/<case>` shows how its SUV is derived.
#include <cstdio>
#include <fstream>

#include "tests/pet_vendor_cases.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: write_pet_cases DIR\n");
    return 2;
  }
  const closeup_test::fs::path dir = argv[1];
  closeup_test::fs::create_directories(dir);
  std::ofstream list(dir / "cases.txt");
  for (const closeup_test::PetCase& c : closeup_test::pet_vendor_cases()) {
    closeup_test::write_pet_case(dir / c.name, c);
    list << c.name << "  " << c.what << "\n";
  }
  if (!list) {
    std::fprintf(stderr, "%s: cannot write cases.txt\n", argv[1]);
    return 1;
  }
  return 0;
}
