"""tools/mitsuba-chiang's body (run it through that script, which sets up Mitsuba).

Check 1, the BSDF: Mitsuba's `hair` eval against Tressel's chiang_f (the probe) at
random direction pairs and fibre offsets.
Check 2, an image: a style scene's strands rendered by both with one directional
light, hair only, opaque fibres, direct lighting; `tressel diff --blur 2`.
"""
import argparse
import json
import os
import re
import subprocess
import sys
import time

import numpy as np
import mitsuba as mi

mi.set_variant("llvm_ad_rgb")

EUMELANIN = np.array([0.419, 0.697, 1.37])  # pbrt-v4's, as Tressel's sigma_a_from_melanin
PHEOMELANIN = np.array([0.187, 0.4, 1.05])


def load_jsonc(path):
    text = open(path).read()
    text = re.sub(r"^\s*//.*$", "", text, flags=re.M)
    return json.loads(text)


def hair_bsdf(a, sigma_a):
    return {
        "type": "hair",
        "longitudinal_roughness": a.beta_m,
        "azimuthal_roughness": a.beta_n,
        "scale_tilt": a.alpha,
        "int_ior": a.eta,
        "ext_ior": 1.0,
        "sigma_a": {"type": "rgb", "value": [float(x) for x in sigma_a]},
    }


def check_bsdf(a, sigma_a, n=20000):
    """Mitsuba's eval (its frame: y along the fibre, z the normal) against the probe."""
    bsdf = mi.load_dict(hair_bsdf(a, sigma_a))
    rng = np.random.default_rng(1)

    def dirs(k):
        z = rng.uniform(-1, 1, k)
        p = rng.uniform(0, 2 * np.pi, k)
        r = np.sqrt(1 - z * z)
        return np.stack([r * np.cos(p), z, r * np.sin(p)], 1)

    wi, wo = dirs(n), dirs(n)
    wi[:, 2] = np.abs(wi[:, 2])  # the eye in front of the surface it hit
    si = mi.SurfaceInteraction3f()
    si.sh_frame = mi.Frame3f(mi.Vector3f(1, 0, 0), mi.Vector3f(0, 1, 0), mi.Vector3f(0, 0, 1))
    si.n = mi.Normal3f(0, 0, 1)
    si.wi = mi.Vector3f(wi[:, 0], wi[:, 1], wi[:, 2])
    m = np.array(bsdf.eval(mi.BSDFContext(), si, mi.Vector3f(wo[:, 0], wo[:, 1], wo[:, 2])))
    m = m.T if m.shape[0] == 3 else m
    pairs = "\n".join(" ".join(f"{x:.9g}" for x in list(wi[k]) + list(wo[k])) for k in range(n))
    args = [a.probe, str(a.beta_m), str(a.beta_n), str(a.alpha), str(a.eta)]
    args += [str(float(x)) for x in sigma_a]
    out = subprocess.run(args, input=pairs, capture_output=True, text=True, check=True).stdout
    t = np.array([[float(x) for x in line.split()] for line in out.strip().split("\n")])
    scale = np.maximum(np.abs(m), np.abs(t)).max(axis=1, keepdims=True)
    rel = np.abs(m - t) / np.maximum(scale, 1e-3)
    print(f"BSDF check: {n} random (wi, wo, h): max |Mitsuba - Tressel| / max(value, 1e-3) = "
          f"{rel.max():.2e}, mean {rel.mean():.2e}; sum of values Mitsuba {m.sum():.6g}, "
          f"Tressel {t.sum():.6g}")
    return rel.max()


def far_head_obj(path):
    # One small triangle far below the view: the hair file needs a head, this one
    # neither shows nor shadows (the light comes from above).
    with open(path, "w") as f:
        f.write("v 0 -50 0\nv 0.1 -50 0\nv 0 -50 0.1\nf 1 2 3\n")


def tressel_scene(a, style, work, light, sigma_a):
    cam = style.get("camera", {})
    return {
        "seed": 1,
        "camera": {k: cam[k] for k in ("position", "look_at", "up", "fov_y") if k in cam},
        "lights": [{"type": "directional", "direction": light, "color": [1, 1, 1],
                    "intensity": a.irradiance, "shadows": True}],
        "head": {"source": "obj", "path": os.path.join(work, "far_head.obj")},
        "hair": {"source": "file", "path": os.path.join(work, "hair.hair"), "use_colors": False},
        "material": {"hair": {"model": "chiang", "eta": a.eta, "beta_m": a.beta_m,
                              "beta_n": a.beta_n, "alpha": a.alpha,
                              "sigma_a": [float(x) for x in sigma_a], "opacity": 1.0}},
        "render": {"mode": "strands", "width": a.size, "height": a.size, "spp": a.spp,
                   "ambient": [0, 0, 0], "background": [0, 0, 0], "shadows": True,
                   "bounces": 0},
        "output": {"path": os.path.join(work, "tressel.exr"), "preview": False},
    }


def mitsuba_scene(a, sc, work, light, sigma_a):
    cam = sc["camera"]
    to_world = mi.ScalarTransform4f().look_at(origin=cam["position"], target=cam["look_at"],
                                              up=cam["up"])
    return {
        "type": "scene",
        "integrator": {"type": "direct", "emitter_samples": 1, "bsdf_samples": 0},
        "sensor": {
            "type": "perspective", "fov": cam["fov_y"], "fov_axis": "y", "to_world": to_world,
            "sampler": {"type": "independent", "sample_count": a.spp},
            "film": {"type": "hdrfilm", "width": a.size, "height": a.size,
                     "rfilter": {"type": "tent"}, "pixel_format": "rgb"},
        },
        "light": {"type": "directional", "direction": [-x for x in light],
                  "irradiance": {"type": "rgb", "value": [a.irradiance] * 3}},
        "hair": {"type": "bsplinecurve", "filename": os.path.join(work, "hair.txt"),
                 "bsdf": hair_bsdf(a, sigma_a)},
    }


def blur(img, sigma):
    r = int(3 * sigma + 0.5)
    x = np.arange(-r, r + 1)
    k = np.exp(-0.5 * (x / sigma) ** 2)
    k /= k.sum()
    pad = np.pad(img, ((r, r), (r, r), (0, 0)), mode="edge")
    tmp = sum(k[i] * pad[:, i:i + img.shape[1]] for i in range(2 * r + 1))
    return sum(k[i] * tmp[i:i + img.shape[0]] for i in range(2 * r + 1))


def to_png(img, path, exposure):
    rgb = np.clip(img[:, :, :3] * exposure, 0, None).astype(np.float32)
    mi.Bitmap(rgb).convert(mi.Bitmap.PixelFormat.RGB, mi.Struct.Type.UInt8, True).write(path)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--root", required=True)
    p.add_argument("--tressel", required=True)
    p.add_argument("--probe", required=True)
    p.add_argument("--scene", default=None)
    p.add_argument("--size", type=int, default=256)
    p.add_argument("--spp", type=int, default=4096)
    p.add_argument("--out", default=None)
    p.add_argument("--eumelanin", type=float, default=1.3)
    p.add_argument("--pheomelanin", type=float, default=0.0)
    p.add_argument("--beta-m", dest="beta_m", type=float, default=0.3)
    p.add_argument("--beta-n", dest="beta_n", type=float, default=0.3)
    p.add_argument("--alpha", type=float, default=2.0)
    p.add_argument("--eta", type=float, default=1.55)
    p.add_argument("--irradiance", type=float, default=2.0)
    p.add_argument("--light", type=float, nargs=3, default=[0.3, 0.5, 1.0],
                   help="direction toward the light (normalized here)")
    p.add_argument("--exposure", type=float, default=8.0, help="for the PNGs only")
    p.add_argument("--no-noise-floor", dest="noise_floor", action="store_false",
                   help="skip the second Tressel render (another seed) that measures the noise")
    a = p.parse_args()
    scene_path = a.scene or os.path.join(a.root, "scenes", "short_hair.json")
    work = os.path.abspath(a.out or os.path.join(a.root, "build", "mitsuba-chiang"))
    os.makedirs(work, exist_ok=True)
    # Mitsuba's own melanin mapping is a spectral fit, not pbrt's RGB coefficients:
    # both renderers get the same sigma_a instead.
    sigma_a = a.eumelanin * EUMELANIN + a.pheomelanin * PHEOMELANIN
    print(f"mitsuba {mi.__version__}, variant llvm_ad_rgb; beta_m {a.beta_m}, beta_n "
          f"{a.beta_n}, alpha {a.alpha}, eta {a.eta}, sigma_a {np.round(sigma_a, 4).tolist()} "
          f"(eumelanin {a.eumelanin}, pheomelanin {a.pheomelanin})")
    bsdf_error = check_bsdf(a, sigma_a)

    style = load_jsonc(scene_path)
    light = np.array(a.light)
    light = (light / np.linalg.norm(light)).tolist()
    subprocess.run([a.tressel, "export", scene_path, "-o", os.path.join(work, "hair.hair"),
                    "--samples", "2"], check=True, capture_output=True)
    far_head_obj(os.path.join(work, "far_head.obj"))
    sc = tressel_scene(a, style, work, light, sigma_a)
    scene_file = os.path.join(work, "tressel_scene.json")
    json.dump(sc, open(scene_file, "w"), indent=2)
    # The Mitsuba curves are the strands Tressel reads back from the file, exactly.
    subprocess.run([a.tressel, "export", scene_file, "-o", os.path.join(work, "hair.txt")],
                   check=True, capture_output=True)
    t0 = time.time()
    r = subprocess.run([a.tressel, "render", scene_file], check=True, capture_output=True,
                       text=True)
    t_tressel = time.time() - t0
    print("tressel render:", " | ".join(l.strip() for l in r.stdout.split("\n")
                                        if re.match(r"\s+(render|rays|hair model)\s", l)))
    t0 = time.time()
    img = mi.render(mi.load_dict(mitsuba_scene(a, sc, work, light, sigma_a)))
    mi.Bitmap(img).write(os.path.join(work, "mitsuba.exr"))
    t_mitsuba = time.time() - t0
    print(f"times (wall, this machine): tressel {t_tressel:.1f} s (with modeling and BVH), "
          f"mitsuba {t_mitsuba:.1f} s (with scene load)")

    def diff(x, y, out=None):
        args = [a.tressel, "diff", "--blur", "2", x, y] + (["-o", out] if out else [])
        text = subprocess.run(args, capture_output=True, text=True).stdout
        return text, float(re.search(r"RMSE\s+(\S+)", text).group(1))

    text, rmse = diff(os.path.join(work, "tressel.exr"), os.path.join(work, "mitsuba.exr"),
                      os.path.join(work, "diff.exr"))
    print("tressel diff --blur 2 tressel.exr mitsuba.exr:\n" + text.rstrip())
    floor = None
    if a.noise_floor:
        # The same Tressel render with other pixel samples: the Monte Carlo noise alone.
        sc2 = dict(sc, seed=2, output={"path": os.path.join(work, "tressel_seed2.exr"),
                                       "preview": False})
        json.dump(sc2, open(os.path.join(work, "tressel_seed2.json"), "w"), indent=2)
        subprocess.run([a.tressel, "render", "-q", os.path.join(work, "tressel_seed2.json")],
                       check=True)
        floor = diff(os.path.join(work, "tressel.exr"), os.path.join(work, "tressel_seed2.exr"))[1]

    t = np.array(mi.Bitmap(os.path.join(work, "tressel.exr")))
    hair = t[:, :, 5] > 0.99  # coverage: fully covered pixels
    t = t[:, :, :3]
    m = np.array(mi.Bitmap(os.path.join(work, "mitsuba.exr")))[:, :, :3]
    mean = t[hair].mean()
    # About tressel diff's --blur 2 (OpenImageIO's gaussian kernel of width 4: sigma 1 px).
    tb, mb = blur(t, 1.0), blur(m, 1.0)
    rmse_hair = np.sqrt(((tb - mb)[hair] ** 2).mean())
    print(f"mean hair radiance (Tressel, fully covered pixels): {mean:.6f}; Mitsuba there "
          f"{m[hair].mean():.6f} (ratio Mitsuba / Tressel {m[hair].mean() / mean:.4f})")
    print(f"RMSE after the blur, as a share of the mean hair radiance: image (tressel diff) "
          f"{100 * rmse / mean:.2f}%; hair pixels only {100 * rmse_hair / mean:.2f}%")
    if floor is not None:
        print(f"noise floor: Tressel seed 1 against seed 2, same measure: image "
              f"{100 * floor / mean:.2f}%")
    print(f"target (image RMSE < 2% of the mean hair radiance): "
          f"{'met' if rmse < 0.02 * mean else 'NOT met'}; BSDF max rel error {bsdf_error:.1e}")

    images = os.path.join(a.root, "docs", "images")
    os.makedirs(images, exist_ok=True)
    gap = np.zeros((t.shape[0], 4, 3), np.float32)
    to_png(np.concatenate([t, gap, m], 1), os.path.join(images, "chiang_vs_mitsuba.png"),
           a.exposure)
    absdiff = np.abs(tb - mb)
    to_png(np.concatenate([absdiff, gap, np.abs(t - m)], 1),
           os.path.join(images, "chiang_vs_mitsuba_diff.png"), 10 * a.exposure)
    print(f"wrote {images}/chiang_vs_mitsuba.png (Tressel | Mitsuba, exposure {a.exposure}) and "
          f"chiang_vs_mitsuba_diff.png (|difference| blurred | unblurred, x{10 * a.exposure})")


if __name__ == "__main__":
    sys.exit(main())
