"""Subcommands that make and inspect datasets: `render`, `preview`, `check`, `stats`, `export-blend`."""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

from clearstereo.errors import UserError
from clearstereo.fileio import check_writable_dir, check_writable_file

log = logging.getLogger("clearstereo")


def _duration(seconds: float) -> str:
    m, s = divmod(seconds, 60)
    return f"{int(m)} min {s:.0f} s" if m else f"{s:.1f} s"


def require_dataset(path: str) -> Path:
    """The dataset folder a subcommand reads, or one line saying it is not one."""
    root = Path(path)
    if not root.is_dir():
        raise UserError(f"{root}: no such directory")
    if not (root / "scenes").is_dir():
        raise UserError(f"{root}: not a clearstereo dataset (no scenes/ folder)")
    return root


def _labels(text: str) -> list[str]:
    """--labels: all, none, or some of OPTIONAL_LABELS, comma-separated (checked by the config, which names them)."""
    from clearstereo.sample_format import OPTIONAL_LABELS

    words = [w.strip() for w in text.split(",") if w.strip()]
    unknown = [w for w in words if w not in OPTIONAL_LABELS] if words not in (["all"], ["none"]) else []
    if unknown:
        raise argparse.ArgumentTypeError(
            f"expected some of {', '.join(OPTIONAL_LABELS)}, comma-separated (or all, none), got {', '.join(unknown)}"
        )
    return list(OPTIONAL_LABELS) if words == ["all"] else [] if words == ["none"] else words


def cmd_render(args) -> int:
    from clearstereo.dataset.config import FLAG_FIELDS, load_config
    from clearstereo.dataset.generate import generate
    from clearstereo.dataset.sharding import parse_shard

    if args.preset and args.config:
        raise UserError("give either --preset or --config (a config file may name its preset)")
    if args.workers < 1:
        raise UserError(f"--workers: expected >= 1, got {args.workers}")
    # flags not given are None (store_true ones too), so they leave the config's value alone
    cfg = load_config(args.preset, args.config, args.set, **{k: getattr(args, k) for k in FLAG_FIELDS})
    shard = parse_shard(args.shard)
    s = generate(args.out, cfg, shard=shard, workers=args.workers, overwrite=args.overwrite, progress=not args.quiet)
    log.debug("summary: %s", json.dumps(s))
    rate = f", {s['pairs_per_min']:.1f} pairs/min" if s["rendered"] else ""
    log.info(
        "done: rendered %d samples in %s%s; %s of %d present in %s",
        s["rendered"],
        _duration(s["seconds"]),
        rate,
        s["present"],
        s["expected"],
        s["out"],
    )
    return 0


def cmd_preview(args) -> int:
    from clearstereo.dataset.preview import contact_sheet

    root = require_dataset(args.dataset)
    if args.max_samples < 1:
        raise UserError(f"--max-samples: expected >= 1, got {args.max_samples}")
    out = Path(args.out) if args.out else root / "preview.png"
    check_writable_file(out, "--out")
    if out.suffix.lower() not in (".png", ".jpg", ".jpeg"):
        raise UserError(f"--out {out}: expected a .png or .jpg file name")
    try:
        if args.illumination < 0:
            raise UserError(f"--illumination: expected >= 0, got {args.illumination}")
        written = contact_sheet(root, out, args.max_samples, tuple(args.tiles), args.illumination)
    except ValueError as e:
        raise UserError(str(e)) from None
    print(written)
    return 0


def cmd_check(args) -> int:
    from clearstereo.dataset.check import survey
    from clearstereo.dataset.sharding import parse_shard

    root = Path(args.dataset)
    if not (args.repair and (root / "manifest.json").is_file()):  # --repair rebuilds a dataset whose scenes/ went
        root = require_dataset(args.dataset)
    if args.workers < 1:
        raise UserError(f"--workers: expected >= 1, got {args.workers}")
    shard = parse_shard(args.shard)
    if args.repair:
        from clearstereo.dataset.generate import repair

        fixed = repair(root, progress=not args.quiet, workers=args.workers, shard=shard)
        print(
            f"repaired {len(fixed['repaired'])} samples"
            + (f": {', '.join(f'{i:06d}' for i in fixed['repaired'])}" if fixed["repaired"] else "")
        )
    # after a repair, only the samples it rendered again are read again (the others' findings stand)
    known, again = (fixed["survey"], [f"{i:06d}" for i in fixed["repaired"]]) if args.repair else (None, ())
    found = survey(root, args.workers, shard, progress=not args.quiet and sys.stderr.isatty(), known=known, again=again)
    for name, problems in found.bad.items():
        for p in problems:
            print(f"BAD {name}: {p}")
    if len(found.renderers) > 1:
        print(
            "NOTE: the samples were rendered differently, so their images differ in noise and shading: "
            + ", ".join(f"{k} ({v})" for k, v in sorted(found.renderers.items()))
        )
    for feature, rec in found.placements.items():
        if rec["placed"] < rec["asked"]:
            why = "; ".join(f"{w} ({k})" for w, k in sorted(rec["not placed"].items()))
            print(f"NOTE: {feature.replace('_', ' ')} asked for in {rec['asked']} samples, placed in {rec['placed']}: {why}")
    if found.unjudged:
        names = sorted(found.unjudged)
        print(
            f"NOTE: {len(names)} good samples unjudged by the photometric test (too little texture inside surfaces to tell a "
            f"1-px shift from noise): {', '.join(names[:8])}{', ...' if len(names) > 8 else ''}"
        )
    good = found.checked - len([k for k in found.bad if k != "manifest.json"])
    of = f" of shard {shard[0]}/{shard[1]}" if shard[1] > 1 else ""
    print(f"{good} of {found.checked} samples{of} good" + ("" if not found.bad else f", {len(found.bad)} problem entries"))
    return 1 if found.bad else 0


def cmd_stats(args) -> int:
    from clearstereo.dataset.stats import dataset_stats, stats_figure
    from clearstereo.fileio import write_json

    root = require_dataset(args.dataset)
    out = Path(args.out) if args.out else root
    check_writable_dir(out, "--out")
    try:
        stats = dataset_stats(root, progress=sys.stderr.isatty())
    except ValueError as e:
        raise UserError(str(e)) from None
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "stats.json", stats)
    stats_figure(stats, out / "stats.png")
    top = ", ".join(f"{k} {100 * v:.1f} %" for k, v in stats["class_pixel_share"].items())
    print(f"{stats['samples']} samples; pixels per class: {top}; written {out / 'stats.json'} and {out / 'stats.png'}")
    return 0


def cmd_real(args) -> int:
    from clearstereo.dataset.realpairs import PAIRS, write_pair

    scene = write_pair(args.name, args.out)
    log.info("wrote %s (%s layout): evaluate with --dataset %s=%s", scene, PAIRS[args.name][0], PAIRS[args.name][0], args.out)
    return 0


def cmd_export_blend(args) -> int:
    from clearstereo.render.backends import make_backend
    from clearstereo.scenes.description.scene import load_scene

    scene_file = Path(args.sample) / "scene.json"
    if not scene_file.is_file():
        raise UserError(f"{args.sample}: not a sample folder (no scene.json)")
    out = Path(args.out)
    if out.suffix != ".blend":
        raise UserError(f"{out}: expected a .blend file name")
    scene = load_scene(scene_file)
    out.parent.mkdir(parents=True, exist_ok=True)
    settings = rendered_with(Path(args.sample))
    make_backend("blender", **settings).export_blend(scene, scene.world_meshes(), out)
    print(f"{out} (Cycles: " + ", ".join(f"{k} {v}" for k, v in settings.items()) + ", as the sample was rendered)" if settings else out)
    return 0


def rendered_with(sample: Path) -> dict:
    """The sample's sample count, path depth and denoising (meta.json's renderer record), for Cycles to match."""
    from clearstereo.fileio import read_json

    try:
        r = read_json(sample / "meta.json").get("renderer") or {}
    except (OSError, ValueError, AttributeError):
        return {}
    out = {k: r[k] for k in ("spp", "max_depth") if isinstance(r.get(k), int) and r[k] > 0}
    if "denoise" in r:
        out["denoise"] = bool(r["denoise"])
    return out


def _add_backend_flags(parser) -> None:
    """A flag for each backend's own option (render.backends), typed from its field."""
    import typing

    from clearstereo.render.backends import option_fields

    for name, (f, tp) in option_fields().items():
        if "help" not in f.metadata:
            continue
        flag = f"--{name.replace('_', '-')}"
        if typing.get_origin(tp) is not typing.Literal:  # Optional[X] -> X
            tp = next((a for a in typing.get_args(tp) if a is not type(None)), tp)
        if tp is bool:
            parser.add_argument(flag, action="store_true", default=None, help=f.metadata["help"])
        elif typing.get_origin(tp) is typing.Literal:
            parser.add_argument(flag, choices=typing.get_args(tp), help=f.metadata["help"])
        else:
            parser.add_argument(flag, type=tp, help=f.metadata["help"])


def _render_parser(sub, formatter) -> None:
    from clearstereo.cliargs import add_set_option
    from clearstereo.render.backends import BACKENDS, preset_defaults
    from clearstereo.sample_format import OPTIONAL_LABELS, STORAGES
    from clearstereo.scenes.description.presets import PRESETS

    r = sub.add_parser("render", formatter_class=formatter, help="generate a dataset of rendered stereo pairs with exact ground truth")
    r.add_argument("--preset", help=f"{' | '.join(PRESETS)} (default: the config's, else tabletop)")
    r.add_argument("--config", help="YAML/TOML/JSON dataset config (see docs/scenes.md; default: none, the preset alone)")
    r.add_argument("--out", required=True, help="output dataset folder")
    r.add_argument("--num-scenes", type=int, help="number of samples (default: the config's)")
    r.add_argument("--seed", type=int, help="dataset seed (default: the config's)")
    r.add_argument("--backend", help=f"{' | '.join(BACKENDS)} (default: the config's, else mitsuba)")
    by_preset = ", ".join(
        f"{p} {b} {cls.PRESET_DEFAULTS[p]['spp']}" for p in PRESETS for b, (cls, _) in BACKENDS.items() if p in cls.PRESET_DEFAULTS
    )
    others = preset_defaults(None, next(iter(BACKENDS)))["spp"]
    r.add_argument("--spp", type=int, help=f"samples per pixel (default: the config's, else the preset's: {by_preset}; others {others})")
    r.add_argument("--width", type=int, help="image width in pixels (default: the preset's: tiny 64, the others 480)")
    r.add_argument("--height", type=int, help="image height in pixels (default: the preset's: tiny 48, the others 270)")
    r.add_argument("--exr", action="store_true", default=None, help="also write linear left.exr / right.exr")
    r.add_argument(
        "--illuminations",
        type=int,
        help="lighting set-ups per scene, sharing one ground truth (illuminations/<k>/left.png ...; default 1)",
    )
    r.add_argument(
        "--storage",
        choices=STORAGES,
        help="standard: PFM disparities and ZIP EXRs, as other toolkits read them (the default); compact: the same values, "
        "bit for bit, in about half the bytes (disparities as EXR, Zstandard EXRs, optimised PNGs; OpenEXR >= 3.4)",
    )
    r.add_argument(
        "--labels",
        type=_labels,
        help=f"the optional labels to write, comma-separated, from {', '.join(OPTIONAL_LABELS)}; all (the default) or none "
        "(the views, first-surface and behind-glass disparities, occlusion, class, instance and material maps always are)",
    )
    r.add_argument(
        "--denoise",
        action=argparse.BooleanOptionalAction,
        help="Intel Open Image Denoise on both views, guided by albedo and normals (both backends; default: the preset's, "
        "room on where the denoiser is installed, else off)",
    )
    r.add_argument(
        "--sensor",
        action=argparse.BooleanOptionalAction,
        help="the camera's sensor: shot and read noise, blur, vignetting, each view its own (default: the preset's, room on, "
        "its gain following the metered exposure; others off); the ground truth is the same either way",
    )
    _add_backend_flags(r)
    r.add_argument("--shard", help="I/N: render every N-th sample starting at I (default: SLURM array, else all)")
    r.add_argument("--workers", type=int, default=1, help="parallel render processes")
    r.add_argument(
        "--overwrite",
        action="store_true",
        help="re-render samples that exist, or write into a folder holding other files (deletes none of them)",
    )
    add_set_option(r, "scene.objects.count=[2,4]")
    r.add_argument("--quiet", action="store_true", help="no progress bar")
    r.set_defaults(fn=cmd_render)


def add_parsers(sub, formatter) -> None:
    _render_parser(sub, formatter)

    v = sub.add_parser("preview", formatter_class=formatter, help="write a contact sheet PNG of a dataset")
    v.add_argument("dataset", help="dataset folder (holding scenes/)")
    v.add_argument("--out", help="PNG path (default DATASET/preview.png)")
    v.add_argument("--max-samples", type=int, default=16, help="rows of the sheet")
    v.add_argument(
        "--tiles",
        nargs="+",
        default=["left", "right", "disparity", "behind", "class", "occlusion"],
        help="columns, from: left right disparity behind class occlusion material instance layers",
    )
    v.add_argument(
        "--illumination",
        type=int,
        default=0,
        help="the views of this lighting set-up (render --illuminations K: 0..K-1; default: 0, the scene's own lights)",
    )
    v.set_defaults(fn=cmd_preview)

    c = sub.add_parser("check", formatter_class=formatter, help="validate every sample of a dataset; non-zero exit naming bad samples")
    c.add_argument("dataset", help="dataset folder")
    c.add_argument("--repair", action="store_true", help="first re-render every sample that fails the check (and the missing ones)")
    c.add_argument("--quiet", action="store_true", help="no progress bar")
    c.add_argument("--workers", type=int, default=1, help="processes reading the samples in parallel")
    c.add_argument("--shard", help="I/N: check (and --repair) every N-th sample starting at I (default: SLURM array, else all)")
    c.set_defaults(fn=cmd_check)

    st = sub.add_parser("stats", formatter_class=formatter, help="dataset statistics: JSON and a PNG figure")
    st.add_argument("dataset", help="dataset folder")
    st.add_argument("--out", help="folder for stats.json and stats.png (default: the dataset folder)")
    st.set_defaults(fn=cmd_stats)

    b = sub.add_parser(
        "export-blend", formatter_class=formatter, help="write a sample's scene as a .blend (both cameras, materials, lights)"
    )
    b.add_argument("sample", help="a sample folder (holding scene.json)")
    b.add_argument("out", help="OUT.blend")
    b.set_defaults(fn=cmd_export_blend)

    rp = sub.add_parser(
        "real", formatter_class=formatter, help="write a real stereo pair with ground truth that a package ships, in its benchmark's layout"
    )
    from clearstereo.dataset.realpairs import PAIRS

    rp.add_argument("name", choices=list(PAIRS), help="motorcycle: Middlebury 2014 Motorcycle, 741x500 (scikit-image's)")
    rp.add_argument("--out", required=True, help="folder to write it into (the Middlebury reader's root)")
    rp.set_defaults(fn=cmd_real)
