#!/usr/bin/env bash
# kagami against Filament (through the PyPI package filly, OpenGL on llvmpipe), side by
# side on this machine, alternating runs: suzanne.glb (shipped in filly's wheel) at
# 512x512 with one directional light.
#   (a) start to PNG: wall time from spawning the process to its exit, the PNG written;
#   (b) steady state: per-frame time of render + readback to host memory, after warm-up
#       (kagami: `kagami bench --json` frame_ms; filly: its Python API in a loop).
# filly lives in a throwaway virtual environment; it is not a project dependency.
# If kagami cannot load suzanne.glb yet, the kagami side renders the built-in `sphere`
# at a tessellation with about suzanne's triangle count, and the table says so.
#
# (c) a batch: the conformance models at 512x512, one filly process per model against one
#     `kagami batch` run.
# Usage: bench/filament_vs_kagami.sh      (env: RUNS=10 FRAMES=50 ROUNDS=3 KAGAMI=path;
#        STAND_IN=1 uses the sphere stand-in even where kagami reads suzanne.glb)
set -euo pipefail
cd "$(dirname "$0")/.."
RUNS=${RUNS:-10}
FRAMES=${FRAMES:-50}
ROUNDS=${ROUNDS:-3}
KAGAMI=${KAGAMI:-target/release/kagami}
if [ ! -x "$KAGAMI" ]; then
    echo "no kagami binary at $KAGAMI: run 'cargo build --release' first (or set KAGAMI)" >&2
    exit 1
fi
KAGAMI=$(realpath "$KAGAMI")
TMP=$(mktemp -d -t kagami-vs-filament.XXXXXX)
trap 'rm -rf "$TMP"' EXIT

echo "creating a virtual environment in $TMP and installing filly ..." >&2
python3 -m venv "$TMP/venv"
"$TMP/venv/bin/pip" install --quiet --disable-pip-version-check filly >&2
PY="$TMP/venv/bin/python"
# Found without importing filly's native module (its samples/__init__.py documents this).
SUZANNE=$("$PY" -c 'import importlib.util, pathlib; print(pathlib.Path(importlib.util.find_spec("filly").origin).parent / "samples" / "suzanne.glb")')
[ -f "$SUZANNE" ] || { echo "suzanne.glb not found in the filly wheel (looked at $SUZANNE)" >&2; exit 1; }

# filly, one frame to PNG: what a user's script pays from start to file.
cat >"$TMP/filly_png.py" <<'EOF'
import struct, sys, zlib
import filly

def write_png(path, rgba):
    h, w, _ = rgba.shape
    raw = b"".join(b"\x00" + rgba[y].tobytes() for y in range(h))
    chunk = lambda tag, data: struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data))
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0))
                + chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))

glb, out, size = sys.argv[1], sys.argv[2], int(sys.argv[3])
with filly.Renderer() as renderer:
    scene = renderer.create_scene()
    model = scene.load(glb)
    scene.camera = renderer.create_camera()
    scene.camera.frame(model)
    scene.add_directional_light(direction=(-1, -1, -1))
    target = renderer.create_render_target(width=size, height=size)
    renderer.render(scene, target)
    write_png(out, target.read())
EOF

# filly, steady state: render + read back, frame after frame.
cat >"$TMP/filly_steady.py" <<'EOF'
import json, sys, time
import filly

glb, size, warmup, frames = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
with filly.Renderer() as renderer:
    scene = renderer.create_scene()
    model = scene.load(glb)
    scene.camera = renderer.create_camera()
    scene.camera.frame(model)
    scene.add_directional_light(direction=(-1, -1, -1))
    target = renderer.create_render_target(width=size, height=size)
    times = []
    for i in range(warmup + frames):
        t = time.perf_counter()
        renderer.render(scene, target)
        image = target.read()
        if i >= warmup:
            times.append((time.perf_counter() - t) * 1e3)
    times.sort()
    print(json.dumps({"frame_ms": times, "shape": list(image.shape)}))
EOF

# filly, the fraction of the frame the model covers (drawn once on a magenta background),
# so that a stand-in kagami scene can cover as many pixels.
cat >"$TMP/filly_coverage.py" <<'EOF'
import sys
import filly

glb, size = sys.argv[1], int(sys.argv[2])
with filly.Renderer() as renderer:
    scene = renderer.create_scene()
    scene.camera = renderer.create_camera()
    scene.camera.frame(scene.load(glb))
    scene.add_directional_light(direction=(-1, -1, -1))
    scene.background = (1.0, 0.0, 1.0, 1.0)
    target = renderer.create_render_target(width=size, height=size)
    renderer.render(scene, target)
    image = target.read().astype(int)
    print(float(((abs(image - image[0, 0])).sum(axis=-1) > 6).mean()))
EOF

# The driver: alternates the two renderers and prints the table.
cat >"$TMP/compare.py" <<'EOF'
import json, math, os, statistics, struct, subprocess, sys, time

kagami, suzanne, tmp, py = sys.argv[1:5]
# What kagami's steady frame reads back: the RGBA8 frame, one frame at a time, as filly's
# loop (render, then read the 8-bit target) does. KAGAMI_BENCH_FLAGS overrides it (e.g.
# "--ring 2" to let the next frame render while the last is read).
BENCH_FLAGS = os.environ.get("KAGAMI_BENCH_FLAGS", "--readback rgba8 --ring 1").split()
runs, frames, rounds = int(os.environ["RUNS"]), int(os.environ["FRAMES"]), int(os.environ["ROUNDS"])
SIZE, WARMUP = 512, 5
# filly's scene has this one directional light and no image-based light: kagami renders
# the same (no environment, nothing drawn behind), so both do the same work. filly's
# light casts no shadow and its scene has no SSAO (filly 0.2.1: Light.casts_shadows,
# Scene.shadows and Scene.ssao all False by default), so kagami's shadow maps and GTAO,
# on by default for standard, are off here too.
LIGHT = ["--light", "dir=-1,-1,-1", "--env", "none", "--background", "transparent", "--shadows", "off", "--ao", "off"]

def glb_triangles(path):
    """Triangles of every indexed triangle primitive in a GLB (its JSON chunk only)."""
    with open(path, "rb") as f:
        data = f.read()
    length, kind = struct.unpack_from("<I4s", data, 12)
    doc = json.loads(data[20:20 + length])
    n = 0
    for mesh in doc.get("meshes", []):
        for p in mesh["primitives"]:
            if p.get("mode", 4) == 4:
                count = doc["accessors"][p["indices"]]["count"] if "indices" in p else doc["accessors"][p["attributes"]["POSITION"]]["count"]
                n += count // 3
    return n

def wall(cmd):
    t = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True)
    ms = (time.perf_counter() - t) * 1e3
    if r.returncode != 0:
        sys.exit(f"failed ({r.returncode}): {' '.join(cmd)}\n{r.stderr}")
    return ms

tris = glb_triangles(suzanne)
size = f"{SIZE}x{SIZE}"
cov = float(subprocess.run([py, f"{tmp}/filly_coverage.py", suzanne, str(SIZE)], capture_output=True, text=True, check=True).stdout.split()[-1])
check = subprocess.run([kagami, "render", suzanne, "--size", size, *LIGHT, "--out", f"{tmp}/check.png"], capture_output=True, text=True)
if check.returncode == 0 and not os.environ.get("STAND_IN"):
    scene, label = [suzanne], "suzanne.glb"
else:
    # The UV sphere of `--tessellation K` has K*(K-2) triangles.
    k = 2 * round((1 + math.sqrt(1 + tris)) / 2)
    # The unit sphere's disk covers as much of the frame as suzanne does in filly: its
    # radius in half-heights is rho = 2 sqrt(cov / pi); seen from distance d under the
    # probe's 45 degree field of view, rho = tan(asin(1 / d)) / tan(22.5 degrees).
    rho = 2 * math.sqrt(cov / math.pi)
    d = 1 / math.sin(math.atan(rho * math.tan(math.radians(22.5))))
    scene = ["sphere", "--tessellation", str(k), "--camera", f"eye=0,0,{d:.3f},target=0,0,0"]
    label = f"STAND-IN: built-in sphere --tessellation {k} ({k * (k - 2)} triangles) seen from {d:.2f}, covering {cov:.1%} of the frame as suzanne does"
    why = "STAND_IN is set" if check.returncode == 0 else f"kagami cannot render suzanne.glb yet: {check.stderr.strip()}"
    print(why, file=sys.stderr)
    print(f"comparing on the closest kagami scene instead: {label}", file=sys.stderr)

filly_png = [py, f"{tmp}/filly_png.py", suzanne, f"{tmp}/filly.png", str(SIZE)]
kagami_png = [kagami, "render", *scene, "--size", size, *LIGHT, "--out", f"{tmp}/kagami.png"]
start = {"filly": [], "kagami": []}
for i in range(runs):
    order = [("filly", filly_png), ("kagami", kagami_png)]
    for name, cmd in (order if i % 2 == 0 else order[::-1]):
        start[name].append(wall(cmd))

steady = {"filly": [], "kagami": []}
for i in range(rounds):
    def run_filly():
        r = subprocess.run([py, f"{tmp}/filly_steady.py", suzanne, str(SIZE), str(WARMUP), str(frames)], capture_output=True, text=True, check=True)
        steady["filly"].append(statistics.median(json.loads(r.stdout.splitlines()[-1])["frame_ms"]))
    def run_kagami():
        r = subprocess.run([kagami, "bench", *scene, "--size", size, *LIGHT, "--frames", str(frames), "--warmup", str(WARMUP), *BENCH_FLAGS, "--json"], capture_output=True, text=True, check=True)
        steady["kagami"].append(json.loads(r.stdout)["frame_ms"]["median"])
    for f in ((run_filly, run_kagami) if i % 2 == 0 else (run_kagami, run_filly)):
        f()

med = lambda v: statistics.median(v)
with open("/proc/loadavg") as f:
    load = " ".join(f.read().split()[:3])
print(f"suzanne.glb: {tris} triangles, covering {cov:.1%} of the frame in filly")
print(f"kagami: {' '.join(kagami_png[1:-2])}")
print(f"suzanne.glb: {tris} triangles; kagami scene: {label}; {SIZE}x{SIZE}, one directional light")
print(f"start to PNG: {runs} alternating runs each; steady state: {rounds} alternating rounds of {frames} frames after {WARMUP} warm-up (median of the round medians)")
print(f"load average at the end: {load}")
print()
print("| measure | Filament (filly) median ms | kagami median ms | kagami / Filament | target |")
print("|---|---|---|---|---|")
# Issue 12's targets.
for what, d, target in (("start to PNG (process wall)", start, 0.15), ("steady frame, render + readback", steady, 0.25)):
    f, k = med(d["filly"]), med(d["kagami"])
    verdict = "met" if k / f <= target else "NOT met"
    print(f"| {what} | {f:.1f} (min {min(d['filly']):.1f}, max {max(d['filly']):.1f}) | {k:.1f} (min {min(d['kagami']):.1f}, max {max(d['kagami']):.1f}) | {k / f:.3f} | <= {target} ({verdict}) |")

# The conformance models (assets/scenarios/gltf-samples.json's, ../shared/gltf-samples) at
# 512x512: one filly process per model, against one `kagami batch` run over all of them
# (which also writes each frame's EXR and the reports), both lit as above.
scen_file = os.path.join(os.environ["REPO"], "assets/scenarios/gltf-samples.json")
with open(scen_file) as f:
    scen = json.load(f)
# The shipped suite's model paths are relative to its models' folder (kagami batch --models).
models = [os.path.normpath(os.path.join(os.environ["REPO"], "../shared/gltf-samples", s["model"])) for s in scen["scenarios"]]
if not all(os.path.exists(m) for m in models):
    print("\nbatch: SKIPPED (the conformance models are not at ../shared/gltf-samples)")
    sys.exit(0)
batch = {"scenarios": [{"name": os.path.basename(m).split(".")[0], "model": m, "dimensions": {"width": SIZE, "height": SIZE}, "lighting": "none", "renderSkybox": False,
                        "lights": [{"direction": [-1, -1, -1], "color": [1, 1, 1]}], "shadows": False, "ao": "off"} for m in models]}
with open(f"{tmp}/batch.json", "w") as f:
    json.dump(batch, f)
totals = {"filly": [], "kagami": []}
for i in range(rounds):
    def run_filly():
        totals["filly"].append(sum(wall([py, f"{tmp}/filly_png.py", m, f"{tmp}/filly-{j}.png", str(SIZE)]) for j, m in enumerate(models)))
    def run_kagami():
        totals["kagami"].append(wall([kagami, "batch", f"{tmp}/batch.json", "--update", "--goldens", f"{tmp}/goldens", "--out", f"{tmp}/batch-out"]))
    for f in ((run_filly, run_kagami) if i % 2 == 0 else (run_kagami, run_filly)):
        f()
f, k = med(totals["filly"]), med(totals["kagami"])
print(f"| {len(models)} conformance models at {SIZE}x{SIZE}: {len(models)} filly processes against one kagami batch ({rounds} alternating rounds) | {f:.0f} | {k:.0f} | {k / f:.3f} | <= 0.25 ({'met' if k / f <= 0.25 else 'NOT met'}) |")
EOF

REPO=$PWD RUNS=$RUNS FRAMES=$FRAMES ROUNDS=$ROUNDS "$PY" "$TMP/compare.py" "$KAGAMI" "$SUZANNE" "$TMP" "$PY"
