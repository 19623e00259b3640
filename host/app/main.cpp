#include "host/app/cli.h"

int main(int argc, char** argv) { return closeup::run_cli(argc, argv); }
