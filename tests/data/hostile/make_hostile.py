#!/usr/bin/python3
"""Writes the hostile corpus next to this script: small corrupt NRRD, DICOM
and transform files, each of which every loader must refuse with one clear
Error (no crash, hang or unbounded allocation). expected.txt lists each entry
and a piece of the message it must give; tests/dicom_io_test.cpp checks them
all and the fuzzers use them as seeds. Needs python3-pydicom. Re-run only to
change the corpus; the files are committed."""

import bz2
import gzip
import os
import shutil
import struct

from pydicom.dataset import Dataset, FileMetaDataset
from pydicom.sequence import Sequence
from pydicom.uid import ExplicitVRLittleEndian

HERE = os.path.dirname(os.path.abspath(__file__))
CT_STORAGE = "1.2.840.10008.5.1.4.1.1.2"
expected = []


def out(name):
    p = os.path.join(HERE, name)
    if os.path.isdir(p):
        shutil.rmtree(p)
    os.makedirs(os.path.dirname(p), exist_ok=True)
    return p


def entry(name, message):
    expected.append((name, message))


def write(name, data, message=None):
    with open(out(name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())
    if message:
        entry(name, message)


# ---- NRRD ---------------------------------------------------------------------

head = "NRRD0004\ntype: short\ndimension: 3\nendian: little\n"
write("nrrd_truncated.nrrd", head + "sizes: 8 8 8\nencoding: raw\n\n" + "x" * 100, "holds 100 bytes")
write("nrrd_overflow.nrrd", head + "sizes: 2147483647 2147483647 2147483647\nencoding: raw\n\n", "2^31")
write("nrrd_size_too_large.nrrd", head + "sizes: 4 4 18446744073709551617\nencoding: raw\n\n", "not an integer")
write("nrrd_claims_more.nhdr", head + "sizes: 16 16 16\nencoding: raw\ndata file: nrrd_claims_more.raw\n",
      "holds 10 bytes")
write("nrrd_claims_more.raw", b"0123456789")
write("nrrd_zero_spacing.nrrd", head + "sizes: 2 2 2\nspacings: 1 0 1\nencoding: raw\n\n" + "x" * 16,
      "must be > 0")
write("nrrd_negative_spacing.nrrd", head + "sizes: 2 2 2\nspacings: 1 1 -2\nencoding: raw\n\n" + "x" * 16,
      "must be > 0")
write("nrrd_nan_direction.nrrd",
      head + "sizes: 2 2 2\nspace: LPS\nspace directions: (1,0,0) (0,NaN,0) (0,0,1)\nencoding: raw\n\n" + "x" * 16,
      "not finite")
write("nrrd_singular.nrrd",
      head + "sizes: 2 2 2\nspace: LPS\nspace directions: (1,0,0) (1,0,0) (0,0,1)\nencoding: raw\n\n" + "x" * 16,
      "singular")
write("nrrd_unknown_type.nrrd", "NRRD0004\ntype: quaternion\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n\n",
      "unknown data type")
write("nrrd_no_magic.nrrd", "NRRD\ntype: short\n", "not a NRRD file")
write("nrrd_vector.nrrd", "NRRD0004\ntype: uchar\ndimension: 4\nsizes: 3 2 2 2\nkinds: vector domain domain domain\n"
      "encoding: raw\n\n" + "x" * 24, "not spatial")
# Claims 4 GiB of floats with 1 KiB of gzip: refused for memory before inflating.
write("nrrd_gzip_bomb.nrrd", ("NRRD0004\ntype: float\ndimension: 3\nsizes: 1024 1024 1024\nendian: little\n"
                              "encoding: gzip\n\n").encode() + gzip.compress(bytes(1 << 20)), "needs")
write("nrrd_gzip_short.nrrd", ("NRRD0004\ntype: uchar\ndimension: 3\nsizes: 64 64 64\nencoding: gzip\n\n").encode()
      + gzip.compress(bytes(1000)), "gzip data holds 1000 bytes")
write("nrrd_gzip_corrupt.nrrd", ("NRRD0004\ntype: uchar\ndimension: 3\nsizes: 8 8 8\nencoding: gzip\n\n").encode()
      + gzip.compress(bytes(512))[:20] + b"\xff" * 40, "corrupt")
write("nrrd_bzip2_corrupt.nrrd", ("NRRD0004\ntype: uchar\ndimension: 3\nsizes: 8 8 8\nencoding: bzip2\n\n").encode()
      + bz2.compress(bytes(512))[:12] + b"\x00" * 40, "corrupt")
write("nrrd_datafile_missing.nhdr", head + "sizes: 2 2 2\nencoding: raw\ndata file: not_there.raw\n",
      "no such file")
write("nrrd_datafile_dir.nhdr", head + "sizes: 2 2 2\nencoding: raw\ndata file: .\n", "not a regular file")
write("nrrd_header_only.nrrd", head + "sizes: 2 2 2\nencoding: raw\n", "no blank line")
write("nrrd_ascii_short.nrrd", "NRRD0004\ntype: float\ndimension: 3\nsizes: 2 2 2\nencoding: ascii\n\n1 2 3\n",
      "holds 3 ascii values")

# ---- DICOM ---------------------------------------------------------------------

uid_counter = [0]


def uid():
    uid_counter[0] += 1
    return "1.2.826.0.1.3680043.2.1125.99.%d" % uid_counter[0]


def ct(rows=4, cols=4, ipp=(0, 0, 0), iop=(1, 0, 0, 0, 1, 0), series="1.2.826.0.1.3680043.2.1125.5.1",
       spp=1, frames=None):
    meta = FileMetaDataset()
    meta.MediaStorageSOPClassUID = CT_STORAGE
    meta.MediaStorageSOPInstanceUID = uid()
    meta.TransferSyntaxUID = ExplicitVRLittleEndian
    ds = Dataset()
    ds.file_meta = meta
    ds.is_little_endian = True
    ds.is_implicit_VR = False
    ds.SOPClassUID = CT_STORAGE
    ds.SOPInstanceUID = meta.MediaStorageSOPInstanceUID
    ds.Modality = "CT"
    ds.StudyInstanceUID = "1.2.826.0.1.3680043.2.1125.5"
    ds.SeriesInstanceUID = series
    ds.ImagePositionPatient = list(ipp)
    ds.ImageOrientationPatient = list(iop)
    ds.PixelSpacing = [1, 1]
    ds.Rows = rows
    ds.Columns = cols
    ds.SamplesPerPixel = spp
    ds.PhotometricInterpretation = "MONOCHROME2" if spp == 1 else "RGB"
    if spp > 1:
        ds.PlanarConfiguration = 0
    ds.BitsAllocated = 16
    ds.BitsStored = 16
    ds.HighBit = 15
    ds.PixelRepresentation = 1
    ds.RescaleSlope = 1
    ds.RescaleIntercept = -1024
    n = 1
    if frames:
        ds.NumberOfFrames = frames
        n = frames
    ds.PixelData = bytes(rows * cols * 2 * spp * n)
    return ds


def save(name, ds):
    path = out(name)
    ds.save_as(path, write_like_original=False)
    return path


def patch(path, old, new):
    assert len(old) == len(new)
    with open(path, "rb") as f:
        data = f.read()
    assert old in data, old
    with open(path, "wb") as f:
        f.write(data.replace(old, new, 1))


p = save("dicom_truncated.dcm", ct(rows=16, cols=16))
with open(p, "r+b") as f:
    f.truncate(os.path.getsize(p) - 100)
entry("dicom_truncated.dcm", "claims 512 bytes")

p = save("dicom_huge_length.dcm", ct())
patch(p, b"\xe0\x7f\x10\x00OW\x00\x00\x20\x00\x00\x00", b"\xe0\x7f\x10\x00OW\x00\x00\xf0\xff\xff\xff")
entry("dicom_huge_length.dcm", "claims 4294967280 bytes")

p = save("dicom_huge_header_length.dcm", ct())
patch(p, b"\x28\x00\x30\x00DS\x08\x00", b"\x28\x00\x30\x00DS\xff\xff")
entry("dicom_huge_header_length.dcm", "claims 65535 bytes")

write("dicom_garbage.dcm", b"\0" * 128 + b"DICM" + b"\x02\x00\x01\x00zz" + os.urandom(0) + b"\x7f" * 60, "at byte")

for name, a, b, message in [
    ("dicom_mixed_sizes", ct(rows=4), ct(rows=5, ipp=(0, 0, 2)), "mixed sizes"),
    ("dicom_mixed_orient", ct(), ct(ipp=(0, 0, 2), iop=(1, 0, 0, 0, 0, -1)), "mixed orientations"),
    ("dicom_duplicate", ct(), ct(), "same position"),
]:
    save(name + "/a.dcm", a)
    save(name + "/b.dcm", b)
    entry(name, message)

save("dicom_rgb.dcm", ct(spp=3))
entry("dicom_rgb.dcm", "colour")

save("dicom_multiframe.dcm", ct(frames=2))
entry("dicom_multiframe.dcm", "multi-frame")

p = save("dicom_nan_position.dcm", ct(ipp=("10", "20", "30")))
patch(p, b"10\\20\\30", b"nan\\0\\0 ")
entry("dicom_nan_position.dcm", "not finite")

# 65535 x 65535 pixels claimed, 32 bytes of pixel data: refused before decoding.
p = save("dicom_huge_dims.dcm", ct(rows=4, cols=4))
patch(p, b"\x28\x00\x10\x00US\x02\x00\x04\x00", b"\x28\x00\x10\x00US\x02\x00\xff\xff")
patch(p, b"\x28\x00\x11\x00US\x02\x00\x04\x00", b"\x28\x00\x11\x00US\x02\x00\xff\xff")
entry("dicom_huge_dims.dcm", "2^31")

# Sequences nested 40 deep (GDCM recurses without a limit).
ds = ct()
inner = Dataset()
inner.PatientID = "x"
for _ in range(40):
    outer = Dataset()
    outer.ReferencedImageSequence = Sequence([inner])
    inner = outer
ds.ReferencedImageSequence = inner.ReferencedImageSequence
save("dicom_deep_nesting.dcm", ds)
entry("dicom_deep_nesting.dcm", "nested more than 32 deep")

write("dicom_no_images/README", "no DICOM files here\n")
entry("dicom_no_images", "no DICOM image series")

# ---- compressed pixel data whose own header disagrees with the DICOM header ---------
# Real pydicom test files with Rows/Columns/BitsAllocated changed. Before the
# codestream check (host/io/dicom/codestream.h) GDCM's JPEG 2000 decoder
# wrote the 64x64 codestream into a buffer of the header's 8x8 (heap
# corruption: the dicom_fuzz finding), the JPEG-LS path aborted on an
# assertion, and RLE and JPEG gave wrong images without an error.
from pydicom import dcmread

PYDICOM = "/usr/lib/python3/dist-packages/pydicom/data/test_files/"


def recoded(name, source, message, **tags):
    ds = dcmread(PYDICOM + source)
    ds.ImagePositionPatient = [0, 0, 0]
    ds.ImageOrientationPatient = [1, 0, 0, 0, 1, 0]
    for k, v in tags.items():
        setattr(ds, k, v)
    path = out(name)
    ds.save_as(path, write_like_original=True)
    entry(name, message)


recoded("dicom_j2k_larger_than_header.dcm", "MR_small_jp2klossless.dcm", "JPEG 2000 codestream holds 64x64",
        Rows=8, Columns=8)
recoded("dicom_j2k_deeper_than_header.dcm", "MR_small_jp2klossless.dcm", "1 sample of 8 bits allocated",
        BitsAllocated=8, BitsStored=8, HighBit=7)
recoded("dicom_jpegls_smaller_than_header.dcm", "MR_small_jpeg_ls_lossless.dcm", "JPEG-LS codestream holds 64x64",
        Rows=128, Columns=128)
recoded("dicom_rle_larger_than_header.dcm", "MR_small_RLE.dcm", "RLE segment 1 holds more", Rows=8, Columns=8)
recoded("dicom_rle_segments.dcm", "MR_small_RLE.dcm", "2 segments", BitsAllocated=8, BitsStored=8, HighBit=7)
recoded("dicom_jpeg_12bit_in_8.dcm", "JPGExtended.dcm", "JPEG codestream holds 256x1024, 1 component(s) of 12 bits",
        BitsAllocated=8, BitsStored=8, HighBit=7)

# ---- transforms -------------------------------------------------------------------

write("transform_bad_last_row.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n1 0 0 1\n", "last row must be 0 0 0 1")
write("transform_singular.txt", "1 0 0 0\n2 0 0 0\n0 0 1 0\n0 0 0 1\n", "singular")
write("transform_nan.tfm", "#Insight Transform File V1.0\nTransform: AffineTransform_double_3_3\n"
      "Parameters: 1 0 0 0 nan 0 0 0 1 0 0 0\nFixedParameters: 0 0 0\n", "not finite")
write("transform_bspline.tfm", "#Insight Transform File V1.0\nTransform: BSplineTransform_double_3_3\n"
      "Parameters: 1 2 3\nFixedParameters: 0 0 0\n", "non-linear")
write("transform_truncated.tfm", "#Insight Transform File V1.0\nTransform: AffineTransform_double_3_3\n"
      "Parameters: 1 0 0 0 1\n", "needs 12 Parameters")
write("transform_binary.tfm", bytes(range(256)) * 4, "not a number")

with open(os.path.join(HERE, "expected.txt"), "w") as f:
    f.write("# entry<TAB>text the loader's one-line Error must contain (written by make_hostile.py)\n")
    for name, message in expected:
        f.write("%s\t%s\n" % (name, message))
print("%d hostile entries" % len(expected))
