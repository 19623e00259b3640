#!/usr/bin/python3
"""The overview MIP of the phantom's CT beside VTK's CPU MIP, in one run.

Writes the phantom (`closeup phantom --out DIR`, CT 512x512x162) unless DIR
already holds it, runs `closeup-bench overview --ct-only` on the same CT
(the built-in phantom that `closeup phantom` writes) and has it write its
camera, then renders the CT file with VTK's vtkFixedPointVolumeRayCastMapper
in MIP blend mode through the same camera (orthographic, same centre, axes
and pixel size), image size and sample distance, and prints both figures
and their ratio. Medians after a warm-up render.

  xvfb-run -a -s "-screen 0 1280x1280x24" bench/vtk_mip.py [--build build] [--data DIR] [--runs N] [--size N]

VTK needs an X display for its render window (Xvfb will do); the script
re-runs itself under xvfb-run when DISPLAY is unset. Environment variables
(POCL_KERNELLIB_NAME, CLOSEUP_PACKET, ...) reach closeup-bench unchanged.
Debian: python3-vtk9 (scripts/setup.sh installs it); run with /usr/bin/python3.
"""
import argparse
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import time


def fail(msg):
    print(f"vtk_mip: error: {msg}", file=sys.stderr)
    sys.exit(1)


def run_closeup(args):
    """closeup-bench overview on the CT; returns its output and the camera."""
    ct = os.path.join(args.data, "ct.nii.gz")
    if not os.path.exists(ct):
        os.makedirs(args.data, exist_ok=True)
        subprocess.run([os.path.join(args.build, "closeup"), "phantom", "--out", args.data], check=True,
                       stdout=subprocess.DEVNULL)
    cam_path = os.path.join(args.data, "overview_camera.json")
    out = subprocess.run([os.path.join(args.build, "closeup-bench"), "overview", "--ct-only", "--quick", "--runs",
                          str(args.runs), "--size", str(args.size), "--camera-out", cam_path],
                         check=True, capture_output=True, text=True)
    with open(cam_path) as f:
        cam = json.load(f)
    return ct, out.stdout, cam


def closeup_rows(text):
    """ms per frame of the CT rows at the device's packet width: the
    colour-only row (window floor) and the exact raw row."""
    rows = {}
    for line in text.splitlines():
        m = re.match(r"CT\s+\S+\s+packet(\d+) (skip window-floor|skip raw|no-skip raw)\s+([\d.]+)", line)
        if m and m.group(2) not in rows:
            rows[m.group(2)] = (int(m.group(1)), float(m.group(3)))
    return rows


def vtk_mip(ct_path, cam, runs):
    import vtk

    reader = vtk.vtkNIFTIImageReader()
    reader.SetFileName(ct_path)
    reader.Update()
    image = reader.GetOutput()
    spacing = image.GetSpacing()
    if tuple(image.GetDimensions()) != tuple(cam["dims"]):
        fail(f"{ct_path} is {image.GetDimensions()}, the benchmark's CT {cam['dims']}")
    if any(v != 0.0 for v in image.GetOrigin()):
        fail("VTK placed the image off its index origin")

    # VTK's data coordinates are index * spacing (origin 0): map the
    # benchmark's world camera through its world-to-index affine.
    w2i = cam["world_to_index"]

    def to_vtk(p, point):
        q = [sum(w2i[r][c] * p[c] for c in range(3)) + (w2i[r][3] if point else 0.0) for r in range(3)]
        return [q[a] * spacing[a] for a in range(3)]

    def unit(v):
        n = sum(x * x for x in v) ** 0.5
        return [x / n for x in v]

    centre = to_vtk(cam["center"], True)
    fwd, up, right = (unit(to_vtk(cam[k], False)) for k in ("forward", "up", "right"))
    # The benchmark's axes must stay orthonormal in VTK's frame (the CT's
    # affine is spacing and a shift), else the two renders differ in shape.
    dots = [sum(a * b for a, b in zip(u, v)) for u, v in ((fwd, up), (fwd, right), (up, right))]
    if max(abs(d) for d in dots) > 1e-6:
        fail("the CT's affine is not a scaled rigid map; the cameras would differ")
    # VTK's image right is forward x up; the benchmark's may be its mirror.
    cross = [fwd[1] * up[2] - fwd[2] * up[1], fwd[2] * up[0] - fwd[0] * up[2], fwd[0] * up[1] - fwd[1] * up[0]]
    mirrored = sum(a * b for a, b in zip(cross, right)) < 0

    w, h = cam["width"], cam["height"]
    scalar = vtk.vtkPiecewiseFunction()
    scalar.AddPoint(0, 1.0)  # opaque everywhere: a pixel shows the ray's max
    scalar.AddPoint(65535, 1.0)
    colour = vtk.vtkColorTransferFunction()
    # Stored values are HU + 1000 (the reader's intercept): window 100..1500 HU
    # as the benchmark's colour rows.
    colour.AddRGBPoint(1100, 0.0, 0.0, 0.0)
    colour.AddRGBPoint(2500, 1.0, 1.0, 1.0)
    prop = vtk.vtkVolumeProperty()
    prop.SetScalarOpacity(scalar)
    prop.SetColor(colour)
    prop.SetInterpolationTypeToLinear()  # trilinear, as the overview
    prop.ShadeOff()

    mapper = vtk.vtkFixedPointVolumeRayCastMapper()
    mapper.SetInputConnection(reader.GetOutputPort())
    mapper.SetBlendModeToMaximumIntensity()
    mapper.SetAutoAdjustSampleDistances(0)
    mapper.SetLockSampleDistanceToInputSpacing(0)
    mapper.SetSampleDistance(cam["sample_mm"])
    mapper.SetInteractiveSampleDistance(cam["sample_mm"])
    mapper.SetImageSampleDistance(1.0)  # one ray per pixel
    volume = vtk.vtkVolume()
    volume.SetMapper(mapper)
    volume.SetProperty(prop)

    renderer = vtk.vtkRenderer()
    renderer.AddVolume(volume)
    renderer.SetBackground(0.0, 0.0, 1.0)
    window = vtk.vtkRenderWindow()
    window.SetOffScreenRendering(1)
    window.AddRenderer(renderer)
    window.SetSize(w, h)
    camera = renderer.GetActiveCamera()
    camera.ParallelProjectionOn()
    camera.SetFocalPoint(*centre)
    camera.SetPosition(*[centre[a] - 2000.0 * fwd[a] for a in range(3)])
    camera.SetViewUp(*up)
    camera.SetParallelScale(0.5 * h * cam["pixel_mm"])
    renderer.ResetCameraClippingRange()

    window.Render()  # warm-up: builds the mapper's tables
    ms, cast_ms = [], []
    for _ in range(runs):
        volume.Modified()
        t0 = time.perf_counter()
        window.Render()
        ms.append(1000.0 * (time.perf_counter() - t0))
        cast_ms.append(1000.0 * mapper.GetTimeToDraw())

    # Geometry check: the pixels VTK covers against the rays that meet the
    # CT's index box, on a 64x64 grid of pixel centres.
    grab = vtk.vtkWindowToImageFilter()
    grab.SetInput(window)
    grab.SetInputBufferTypeToRGB()
    grab.ReadFrontBufferOff()
    grab.Update()
    rgb = grab.GetOutput().GetPointData().GetScalars()
    dims = cam["dims"]
    agree = total = 0
    for gy in range(64):
        for gx in range(64):
            px, py = (gx + 0.5) * w / 64.0, (gy + 0.5) * h / 64.0
            ix, iy = int(px), int(py)
            if mirrored:
                ix = w - 1 - ix
            r_, g_, b_ = rgb.GetTuple3((h - 1 - iy) * w + ix)  # VTK rows bottom up
            vtk_hit = not (b_ > 200 and r_ < 50 and g_ < 50)
            # The benchmark's ray through pixel centre (px, py) in index space.
            o = [cam["center"][a] + cam["right"][a] * (int(px) + 0.5 - 0.5 * w) * cam["pixel_mm"] +
                 cam["up"][a] * (0.5 * h - int(py) - 0.5) * cam["pixel_mm"] for a in range(3)]
            oi = [sum(w2i[r][c] * o[c] for c in range(3)) + w2i[r][3] for r in range(3)]
            di = [sum(w2i[r][c] * cam["forward"][c] for c in range(3)) for r in range(3)]
            t0, t1, hit = -1e300, 1e300, True
            for a in range(3):
                lo, hi = -0.5, dims[a] - 0.5
                if di[a] == 0:
                    hit = hit and lo <= oi[a] <= hi
                    continue
                ta, tb = sorted(((lo - oi[a]) / di[a], (hi - oi[a]) / di[a]))
                t0, t1 = max(t0, ta), min(t1, tb)
            hit = hit and t0 <= t1
            agree += hit == vtk_hit
            total += 1
    return statistics.median(ms), statistics.median(cast_ms), mapper.GetNumberOfThreads(), agree / total


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--data", default=os.path.join(os.environ.get("TMPDIR", "/tmp"), "closeup-vtk-phantom"))
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--size", type=int, default=1024)
    args = ap.parse_args()
    if args.runs < 1 or args.size < 16:
        fail("--runs must be >= 1 and --size >= 16")
    if not os.environ.get("DISPLAY"):
        if not shutil.which("xvfb-run"):
            fail("no DISPLAY and no xvfb-run (apt-get install xvfb)")
        screen = f"-screen 0 {args.size + 256}x{args.size + 256}x24"
        sys.exit(subprocess.run(["xvfb-run", "-a", "-s", screen, sys.executable, *sys.argv]).returncode)
    try:
        ct, text, cam = run_closeup(args)
    except (OSError, subprocess.CalledProcessError) as e:
        fail(f"closeup-bench failed: {e}")
    print(text, end="")
    rows = closeup_rows(text)
    if "skip raw" not in rows:
        fail("closeup-bench printed no CT row")
    vtk_ms, vtk_cast, threads, agree = vtk_mip(ct, cam, args.runs)
    print(f"VTK {__import__('vtk').vtkVersion.GetVTKVersion()} vtkFixedPointVolumeRayCastMapper MIP, CT, "
          f"{cam['width']}x{cam['height']}, sample {cam['sample_mm']:.4f} mm, {threads} threads: "
          f"{vtk_ms:.1f} ms/frame (ray cast {vtk_cast:.1f} ms); covers the same pixels as the overview's rays "
          f"at {100 * agree:.1f} % of 4096 probes")
    for name, (packet, ms) in rows.items():
        print(f"overview {name} (packet {packet}): {ms:.1f} ms/frame, {vtk_ms / ms:.2f}x faster than VTK")


if __name__ == "__main__":
    main()
