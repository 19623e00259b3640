// Co-registration transforms: the world-to-world 4x4 that goes into
// Volume::registration (host/volume.h), which maps the volume's own world
// (RAS mm) to the reference volume's world.
//
// Two file forms:
//
// 1. A plain 4x4 matrix: 16 numbers, row-major, separated by blanks, commas
//    or newlines ('#' starts a comment); the last row must be 0 0 0 1. It is
//    taken as `registration` itself: volume world (RAS) -> reference world (RAS).
//
// 2. An ITK / 3D Slicer transform file (.tfm, .txt: "#Insight Transform File
//    V1.0"), with one transform or a CompositeTransform of several. Linear
//    types: AffineTransform, MatrixOffsetTransformBase, Rigid3DTransform,
//    Euler3DTransform, VersorRigid3DTransform, Similarity3DTransform,
//    ScaleVersor3DTransform, TranslationTransform, IdentityTransform (double or
//    float, _3_3). ITK maps point x of the FIXED image to A (x - c) + c + t in
//    the MOVING image, in LPS coordinates (c = FixedParameters). A file made
//    by registering moving = this volume to fixed = the reference (what ITK,
//    ANTs text output, elastix-to-ITK and Slicer's "save transform" write)
//    therefore maps reference points to this volume's points, so
//        registration = inverse(D * T_itk * D),   D = diag(-1, -1, 1, 1)
//    (conjugation by D turns the LPS map into a RAS map). A composite
//    applies its last transform first: T_itk = T_0 * T_1 * ... * T_n.
//
// Errors are one line: "<file>: <what>: <why>" (line numbers for ITK files).
#pragma once

#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace closeup {

// Reads either form (detected by the "#Insight Transform File" first line)
// and returns the registration matrix (glm: [col][row]). Throws Error for a
// missing file, a malformed matrix, a non-affine last row, non-finite or
// singular matrices, and non-linear ITK transforms (BSpline, displacement).
glm::dmat4 load_transform(const std::string& path);

// The same for text already in memory; `source` names it in messages.
glm::dmat4 parse_transform(const std::string& text, const std::string& source);

// The ITK transform (fixed -> moving, LPS) of one linear ITK transform type
// from its Parameters and FixedParameters, as a 4x4 (glm [col][row]).
// Throws Error (prefixed with `where`) for unknown types or wrong counts.
glm::dmat4 itk_transform_matrix(const std::string& type, const std::vector<double>& parameters,
                                const std::vector<double>& fixed, const std::string& where);

// Writes `registration` as an ITK AffineTransform_double_3_3 file that
// load_transform reads back to the same matrix (for tests and export).
// Written to a temporary file, then renamed over `path`.
void save_itk_transform(const glm::dmat4& registration, const std::string& path);

}  // namespace closeup
