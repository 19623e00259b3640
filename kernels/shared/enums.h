// The enums host and kernels share, written once: the host's enums (Lut,
// Modality, Style3D, Style2D in host/scene/scene.h and host/core/volume.h)
// take their values from these, so an int crosses to the device unchanged.
// Plain C: no includes, so host/core can use it without the OpenCL shims.
#ifndef CLOSEUP_ENUMS_H
#define CLOSEUP_ENUMS_H

// Colour lookup tables (kernels/shared/lut.h).
enum CuLut { CU_LUT_GRAY = 0, CU_LUT_INVERTED_GRAY = 1, CU_LUT_HOT = 2, CU_LUT_RAINBOW = 3 };
// Modality of a volume: styles treat PET (CU_MOD_PT) apart from the anatomy.
enum CuModality { CU_MOD_CT = 0, CU_MOD_PT = 1, CU_MOD_MR = 2, CU_MOD_OTHER = 3 };
// A closeup is a 2D slice view (rectangle) or a 3D ray-cast view (circle).
enum CuKind { CU_KIND_2D = 0, CU_KIND_3D = 1 };
// Styles of a 3D closeup (docs/design.md "One frame", step 2).
enum CuStyle3D { CU_3D_MIP = 0, CU_3D_DVR = 1, CU_3D_ISO = 2, CU_3D_FUSION = 3, CU_3D_PET_CT = 4, CU_3D_GHOSTING = 5 };
// Styles of a 2D closeup: windowed slice, slab MIP / mean, PET fused over anatomy.
enum CuStyle2D { CU_2D_SLICE = 0, CU_2D_MIP = 1, CU_2D_MEAN = 2, CU_2D_FUSED = 3 };
// The marches of the closeup pass (kernels/closeups.cl), as bits of the
// program's CU_MARCHES (macros: the kernel tests them in #if): a program
// built with some of them (the styles a scene shows) compiles in a fraction
// of the time of all of them. Every 2D style is CU_MARCH_2D; fusion,
// PET-modulated CT and ghosting on two or more volumes are CU_MARCH_MULTI
// (on one volume they are DVR).
#define CU_MARCH_2D 1
#define CU_MARCH_MIP 2
#define CU_MARCH_DVR 4
#define CU_MARCH_ISO 8
#define CU_MARCH_MULTI 16
#define CU_MARCH_ALL 31

#endif
