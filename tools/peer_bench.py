"""tools/peer-bench's body (run it through that script, which sets up Mitsuba 3).

Renders one Tressel scene in Tressel and in Mitsuba 3, one after the other, with the
same strands (tressel export .txt), the same head (tressel export .head.obj), the same
camera, the scene's first shadowed light (the only light in both), its resolution and
spp; Mitsuba runs its `direct` integrator with one emitter sample and its `hair` BSDF.
Tressel renders once per run with each curve shape of --shapes (render.curve_shape:
round tubes, flat ray-facing ribbons, linear cones), one after the other. Prints the render times
(median of --runs), the processes' peak memory, the ratios to Mitsuba's, and writes the
first shape's image and Mitsuba's side by side. Asserts nothing: a tool for people.
"""
import argparse
import json
import os
import re
import subprocess
import sys
import time


def load_jsonc(path):
    text = open(path).read()
    text = re.sub(r"^\s*//.*$", "", text, flags=re.M)
    return json.loads(text)


def median(xs):
    xs = sorted(xs)
    return xs[len(xs) // 2]


def run_measured(args, **kw):
    """Runs a child process; returns (stdout, wall seconds, peak resident MB)."""
    t0 = time.time()
    p = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)
    out, err = p.communicate()
    wall = time.time() - t0
    # The child reports its own peak resident memory (peak_rss_kb).
    if p.returncode != 0:
        sys.stderr.write(err)
        raise SystemExit(f"peer-bench: {' '.join(args[:2])} failed (exit {p.returncode})")
    m = re.search(r"^peak_rss_kb (\d+)$", out, flags=re.M)
    return out, wall, (int(m.group(1)) / 1024.0 if m else None)


def tressel_render(a, scene_file, out_exr, work):
    """One `tressel render`; its render time from its stats, its peak RSS from wait4."""
    log = os.path.join(work, "tressel_stats.txt")
    t0 = time.time()
    with open(log, "w") as f:
        p = subprocess.Popen([a.tressel, "render", scene_file, "-o", out_exr, "--no-preview"],
                             stdout=f, stderr=subprocess.DEVNULL)
        _, status, usage = os.wait4(p.pid, 0)
    wall = time.time() - t0
    out = open(log).read()
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"peer-bench: tressel render {scene_file} failed")
    render = float(re.search(r"^\s+render\s+([\d.]+) s", out, flags=re.M).group(1))
    return render, wall, usage.ru_maxrss / 1024.0, out


def first_shadowed_light(sc):
    for l in sc.get("lights", []):
        if l.get("shadows", False) and l.get("type", "directional") == "directional":
            return l
    raise SystemExit("peer-bench: the scene needs a directional light with shadows (Mitsuba's "
                     "directional emitter is the counterpart)")


def tressel_scene(a, sc, scene_dir, work, light):
    """The scene as both renderers draw it: its own settings, the one light, the size."""
    t = dict(sc)
    t["lights"] = [light]
    head = dict(t.get("head", {}))
    if head.get("source") == "obj" and not os.path.isabs(head.get("path", "")):
        head["path"] = os.path.join(scene_dir, head["path"])
    t["head"] = head
    hair = dict(t.get("hair", {}))
    if hair.get("source") == "file" and not os.path.isabs(hair.get("path", "")):
        hair["path"] = os.path.join(scene_dir, hair["path"])
    t["hair"] = hair
    r = dict(t.get("render", {}))
    r["mode"] = "strands"
    r["shadows"] = True
    # Mitsuba's direct integrator has no ambient term and a black background here.
    r["ambient"] = [0, 0, 0]
    r["background"] = [0, 0, 0]
    for k in ("width", "height", "spp"):
        if getattr(a, k) is not None:
            r[k] = getattr(a, k)
    t["render"] = r
    t["output"] = {"path": os.path.join(work, "tressel.exr"), "preview": False}
    return t


def mitsuba_child(a):
    """In its own process (so that its peak memory is its own): load, warm up, render."""
    import mitsuba as mi
    import resource

    mi.set_variant("llvm_ad_rgb")
    spec = json.load(open(a.mitsuba_spec))
    cam = spec["camera"]
    scene = mi.load_dict({
        "type": "scene",
        "integrator": {"type": "direct", "emitter_samples": 1, "bsdf_samples": a.bsdf_samples},
        "sensor": {
            "type": "perspective", "fov": cam["fov_y"], "fov_axis": "y",
            "to_world": mi.ScalarTransform4f().look_at(origin=cam["position"],
                                                       target=cam["look_at"], up=cam["up"]),
            "sampler": {"type": "stratified", "sample_count": spec["spp"]},
            "film": {"type": "hdrfilm", "width": spec["width"], "height": spec["height"],
                     "rfilter": {"type": "tent"}, "pixel_format": "rgb"},
        },
        "light": {"type": "directional", "direction": [-x for x in spec["light_dir"]],
                  "irradiance": {"type": "rgb", "value": spec["irradiance"]}},
        "head": {"type": "obj", "filename": spec["head"], "face_normals": False,
                 "bsdf": {"type": "diffuse",
                          "reflectance": {"type": "rgb", "value": spec["skin"]}}},
        "hair": {"type": "bsplinecurve", "filename": spec["hair"],
                 "bsdf": {"type": "hair", "eumelanin": a.eumelanin,
                          "pheomelanin": a.pheomelanin}},
    })
    t0 = time.time()
    import numpy as np

    # One full render first, not counted: it compiles the kernels. (Every call names
    # the spp: a call with another spp changes the sampler's for the calls after it.)
    np.array(mi.render(scene, spp=spec["spp"]))
    first = time.time() - t0
    times = []
    img = None
    import drjit as dr
    import numpy as np

    for _ in range(a.runs):
        t0 = time.time()
        img = mi.render(scene, spp=spec["spp"])
        # Dr.Jit launches kernels asynchronously: the render is done once its pixels
        # can be read (dr.eval alone returns before the kernel finishes).
        np.array(img)
        dr.sync_thread()
        times.append(time.time() - t0)
    mi.Bitmap(img).write(spec["out"])
    print("mitsuba_times " + " ".join(f"{t:.4f}" for t in times))
    print(f"mitsuba_first {first:.4f}")
    print(f"peak_rss_kb {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}")
    return 0


def side_by_side(a, t_exr, m_exr, png):
    import mitsuba as mi
    import numpy as np

    mi.set_variant("scalar_rgb")
    t = np.array(mi.Bitmap(t_exr))[:, :, :3]
    m = np.array(mi.Bitmap(m_exr))[:, :, :3]
    gap = np.ones((t.shape[0], 8, 3), np.float32)
    img = np.clip(np.concatenate([t, gap, m], 1) * a.exposure, 0, None).astype(np.float32)
    mi.Bitmap(img).convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.UInt8, True).write(png)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--root", required=True)
    p.add_argument("--tressel", required=True)
    p.add_argument("--scene", default=None, help="default: scenes/short_hair_scanned.json")
    p.add_argument("--runs", type=int, default=3)
    p.add_argument("--shapes", default="round,flat,linear",
                   help="Tressel's render.curve_shape values to time, comma-separated "
                   "(default round,flat,linear; the picture shows the first)")
    p.add_argument("--width", type=int, default=None, help="default: the scene's")
    p.add_argument("--height", type=int, default=None, help="default: the scene's")
    p.add_argument("--spp", type=int, default=None, help="default: the scene's")
    p.add_argument("--eumelanin", type=float, default=0.3, help="Mitsuba's hair BSDF")
    p.add_argument("--pheomelanin", type=float, default=0.15, help="Mitsuba's hair BSDF")
    p.add_argument("--bsdf-samples", dest="bsdf_samples", type=int, default=0,
                   help="Mitsuba's direct integrator (Tressel samples lights only)")
    p.add_argument("--exposure", type=float, default=1.0, help="for the picture only")
    p.add_argument("--out", default=None, help="work folder (default build/peer-bench)")
    p.add_argument("--image", default=None, help="side-by-side PNG (default docs/images/"
                   "peer_mitsuba.png)")
    p.add_argument("--mitsuba-child", dest="mitsuba_spec", default=None, help=argparse.SUPPRESS)
    a = p.parse_args()
    if a.mitsuba_spec:
        return mitsuba_child(a)

    scene_path = os.path.abspath(a.scene or os.path.join(a.root, "scenes",
                                                         "short_hair_scanned.json"))
    work = os.path.abspath(a.out or os.path.join(a.root, "build", "peer-bench"))
    os.makedirs(work, exist_ok=True)
    sc = load_jsonc(scene_path)
    # What the scene file leaves out is the built-in default's (tressel default-scene).
    d = subprocess.run([a.tressel, "default-scene"], capture_output=True, text=True,
                       check=True).stdout
    defaults = json.loads(re.sub(r"^\s*//.*$", "", d, flags=re.M))
    light = first_shadowed_light({"lights": sc.get("lights", defaults["lights"])})
    shapes = [s for s in a.shapes.split(",") if s]
    if not shapes or any(s not in ("round", "flat", "linear") for s in shapes):
        raise SystemExit(f"peer-bench: --shapes: a comma-separated list of round, flat, linear "
                         f"(got {a.shapes!r})")
    t = tressel_scene(a, sc, os.path.dirname(scene_path), work, light)
    scene_files = {}
    for s in shapes:
        t["render"]["curve_shape"] = s
        t["output"]["path"] = os.path.join(work, f"tressel_{s}.exr")
        scene_files[s] = os.path.join(work, f"scene_{s}.json")
        json.dump(t, open(scene_files[s], "w"), indent=2)
    scene_file = scene_files[shapes[0]]
    # The dry run says the frame size (the scene's or the overrides).
    dry = subprocess.run([a.tressel, "render", scene_file, "--dry-run"], capture_output=True,
                         text=True, check=True).stdout
    width, height = map(int, re.search(r"^frame (\d+) (\d+)$", dry, flags=re.M).groups())
    spp = t["render"].get("spp", defaults["render"]["spp"])
    for out, what in (("hair.txt", "strands"), ("head.head.obj", "head")):
        subprocess.run([a.tressel, "export", scene_file, "-o", os.path.join(work, out)],
                       check=True, capture_output=True)
    cam = {**defaults["camera"], **sc.get("camera", {})}
    norm = sum(x * x for x in light["direction"]) ** 0.5
    color = light.get("color", [1, 1, 1])
    intensity = light.get("intensity", 1.0)
    skin = sc.get("material", {}).get("skin", {}).get(
        "color", defaults["material"]["skin"]["color"])
    spec = {"camera": cam, "width": width, "height": height, "spp": spp,
            "light_dir": [x / norm for x in light["direction"]],
            "irradiance": [c * intensity for c in color], "skin": skin,
            "head": os.path.join(work, "head.head.obj"), "hair": os.path.join(work, "hair.txt"),
            "out": os.path.join(work, "mitsuba.exr")}
    spec_file = os.path.join(work, "mitsuba.json")
    json.dump(spec, open(spec_file, "w"), indent=2)

    print(f"scene {scene_path}: {width}x{height}, {spp} spp, one directional light with "
          f"shadows; {a.runs} runs each, one renderer after the other")
    tr = {s: [] for s in shapes}
    tw = {s: [] for s in shapes}
    tm = {s: [] for s in shapes}
    stats = ""
    for _ in range(a.runs):
        for s in shapes:
            r, w, m, st = tressel_render(a, scene_files[s],
                                         os.path.join(work, f"tressel_{s}.exr"), work)
            tr[s].append(r), tw[s].append(w), tm[s].append(m)
            stats = stats or st
    hairs = re.search(r"^\s+hairs\s+(\d+)", stats, flags=re.M)
    out, _, m_mem = run_measured([sys.executable, os.path.abspath(__file__), "--root", a.root,
                                  "--tressel", a.tressel, "--mitsuba-child", spec_file,
                                  "--runs", str(a.runs), "--eumelanin", str(a.eumelanin),
                                  "--pheomelanin", str(a.pheomelanin),
                                  "--bsdf-samples", str(a.bsdf_samples)])
    mt = [float(x) for x in re.search(r"^mitsuba_times (.*)$", out, flags=re.M).group(1).split()]
    first = float(re.search(r"^mitsuba_first (\S+)$", out, flags=re.M).group(1))
    print(f"hairs {hairs.group(1) if hairs else '?'}")
    print(f"{'':32} {'render s (median)':>18} {'runs':>24} {'peak MB':>9}")
    for s in shapes:
        print(f"{'Tressel ' + s + ' (fibre shadows)':32} {median(tr[s]):18.3f} "
              f"{' '.join(f'{x:.3f}' for x in tr[s]):>24} {max(tm[s]):9.0f}")
    print(f"{'Mitsuba 3 (direct, 1 emitter)':32} {median(mt):18.3f} "
          f"{' '.join(f'{x:.3f}' for x in mt):>24} {m_mem:9.0f}")
    for s in shapes:
        print(f"ratio Tressel {s} / Mitsuba: render {median(tr[s]) / median(mt):.3f}, peak "
              f"memory {max(tm[s]) / m_mem:.3f}")
    walls = ", ".join(f"{s} {median(tw[s]):.3f} s" for s in shapes)
    print(f"(Tressel's render is its renderer alone, from its stats; its process wall time, "
          f"with modeling and BVH, median: {walls}. Mitsuba's is mi.render after a "
          f"first render that compiles its kernels, {first:.3f} s, not counted.)")
    png = a.image or os.path.join(a.root, "docs", "images", "peer_mitsuba.png")
    side_by_side(a, os.path.join(work, f"tressel_{shapes[0]}.exr"), spec["out"], png)
    print(f"wrote {png} (Tressel | Mitsuba 3)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
