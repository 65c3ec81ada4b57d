"""List, generate, check and import navigation scenes (MJCF files with labelled objects).

  platform scenes list [--categories]               shipped scenes, or the category vocabulary
  platform scenes generate --seed N --out DIR       a procedural apartment (same seed, same bytes)
  platform scenes check PATH...                     compile, step 1 s, labels, reachability
  platform scenes import FILE --category NAME       a mesh as a labelled MJCF object
"""

import argparse
from pathlib import Path

import mujoco

from ovnav.console import emit
from ovnav.errors import UserError
from ovnav.scenes import vocabulary
from ovnav.scenes.library import resolve_scene, shipped_scenes



class _FORMATTER(argparse.ArgumentDefaultsHelpFormatter):
    """Shows defaults, except for options without one (None) and flags."""

    def _get_help_string(self, action: argparse.Action) -> str:
        if action.default is None or action.default is False:
            return action.help or ""
        return super()._get_help_string(action)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``list``, ``generate``, ``check`` and ``import`` subcommands."""
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    commands = parser.add_subparsers(dest="scenes_command", metavar="{list,generate,check,import}", required=True)

    listing = commands.add_parser("list", help="shipped scenes with their rooms, objects and categories",
                                  formatter_class=_FORMATTER)
    listing.add_argument("--categories", action="store_true",
                         help="print the category vocabulary (id, name, synonyms, seen/unseen split) instead")
    listing.add_argument("--json", action="store_true", help="machine-readable output")

    generate = commands.add_parser("generate", help="write a procedural apartment; the same seed gives "
                                   "byte-identical files", formatter_class=_FORMATTER)
    generate.add_argument("--seed", type=int, default=0, help="random seed (integer >= 0)")
    generate.add_argument("--out", type=Path, required=True,
                          help="output folder: <out>/apartment_<seed>.xml and <out>/assets/*.stl")
    generate.add_argument("--rooms", type=int, default=None,
                          help="number of rooms, 3..6 (left out: drawn from the seed)")
    generate.add_argument("--json", action="store_true", help="machine-readable output")

    check = commands.add_parser("check", help="compile, step 1 s and check labels and reachability; exit 0 "
                                "only when every file is clean", formatter_class=_FORMATTER)
    check.add_argument("paths", nargs="+", metavar="PATH",
                       help="scene files (.xml), folders of them, or shipped scene names")
    check.add_argument("--json", action="store_true", help="machine-readable output")

    imp = commands.add_parser("import", help="turn a mesh (.glb/.gltf/.obj/.stl/.ply) into a labelled MJCF "
                              "object with convex collision hulls", formatter_class=_FORMATTER)
    imp.add_argument("file", type=Path, metavar="FILE", help="the mesh file")
    imp.add_argument("--category", required=True,
                     help="vocabulary category or synonym (see 'platform scenes list --categories')")
    imp.add_argument("--out", type=Path, default=Path("."), help="output folder for <category>_<name>.xml and "
                     "assets/; include the fragment from a scene in this folder")
    imp.add_argument("--scale", type=float, default=1.0,
                     help="factor from the file's units to metres (0.01 for centimetres)")
    imp.add_argument("--name", default=None, help="instance name in the label (left out: the file name)")
    imp.add_argument("--hulls", type=int, default=4, help="number of convex collision hulls")
    imp.add_argument("--pos", default="0,0,0", help="body pose x_m,y_m,yaw_deg in the including scene")
    imp.add_argument("--json", action="store_true", help="machine-readable output")


def run(args: argparse.Namespace) -> int:
    """Dispatch to the chosen subcommand; returns the exit status."""
    return {"list": _list, "generate": _generate, "check": _check, "import": _import}[args.scenes_command](args)


def _categories(args: argparse.Namespace) -> int:
    rows = [{"id": vocabulary.category_id(c), "name": c.name, "key": c.key, "synonyms": list(c.synonyms),
             "split": c.split} for c in vocabulary.VOCABULARY]
    lines = [f"{'id':>3}  {'name':<16} {'split':<7} synonyms"]
    lines += [f"{r['id']:>3}  {r['name']:<16} {r['split']:<7} {', '.join(r['synonyms'])}" for r in rows]
    emit(rows, args.json, "\n".join(lines))
    return 0


def scene_summary(path: Path) -> dict:
    """Name, rooms, objects and categories of one scene file."""
    from ovnav.scenes.checks import load_scene

    scene = load_scene(path)
    floors = [mujoco.mj_id2name(scene.model, mujoco.mjtObj.mjOBJ_GEOM, g) or "" for g in range(scene.model.ngeom)]
    rooms = sum(1 for name in floors if name.startswith("floor_")) or 1
    categories = sorted({i.category.name for i in scene.labels.instances})
    return {"name": path.stem, "path": str(path), "rooms": rooms, "objects": len(scene.labels.instances),
            "categories": len(categories), "category_names": categories}


def _list(args: argparse.Namespace) -> int:
    if args.categories:
        return _categories(args)
    rows = [scene_summary(path) for path in shipped_scenes()]
    seen = sorted({name for r in rows for name in r["category_names"]})
    lines = [f"{'scene':<14} {'rooms':>5} {'objects':>7} {'categories':>10}  path"]
    lines += [f"{r['name']:<14} {r['rooms']:>5} {r['objects']:>7} {r['categories']:>10}  {r['path']}" for r in rows]
    lines.append(f"{len(seen)} of {len(vocabulary.VOCABULARY)} categories appear in the shipped scenes")
    emit({"scenes": rows, "categories_covered": seen}, args.json, "\n".join(lines))
    return 0


def _generate(args: argparse.Namespace) -> int:
    from ovnav.scenes.generator import generate, write_scene

    if args.seed < 0:
        raise UserError(f"--seed must be >= 0, not {args.seed}")
    if args.rooms is not None and not 3 <= args.rooms <= 6:
        raise UserError(f"--rooms must be between 3 and 6, not {args.rooms}")
    scene = generate(args.seed, args.rooms)
    try:
        path = write_scene(scene, args.out)
    except OSError as err:
        raise UserError(f"cannot write {args.out}: {err.strerror or err}; give --out a writable folder") from None
    result = {"path": str(path), "seed": args.seed, "rooms": list(scene.rooms), "objects": scene.objects,
              "files": [str(args.out / f) for f in scene.files]}
    emit(result, args.json, f"wrote {path}: {len(scene.rooms)} rooms ({', '.join(scene.rooms)}), "
         f"{scene.objects} objects, {len(scene.files)} mesh files")
    return 0


def _check(args: argparse.Namespace) -> int:
    from ovnav.scenes.checks import check_scene

    reports = []
    for text in _expand(args.paths):
        try:
            path = resolve_scene(text)
        except UserError as err:
            reports.append({"path": text, "ok": False, "problems": [str(err)], "notes": [], "objects": 0,
                            "categories": 0})
            continue
        reports.append(check_scene(path))
    lines = []
    for r in reports:
        if r["ok"]:
            lines.append(f"ok    {r['path']}: {r['objects']} objects, {r['categories']} categories, "
                         f"{r.get('navigable_m2', 0):.1f} m^2 navigable")
        else:
            lines.append(f"FAIL  {r['path']}")
            lines += [f"      - {p}" for p in r["problems"]]
        lines += [f"      note: {n}" for n in r["notes"]]
    failed = sum(not r["ok"] for r in reports)
    lines.append(f"{len(reports) - failed} of {len(reports)} scene files clean")
    emit({"files": reports, "ok": failed == 0}, args.json, "\n".join(lines))
    return 0 if failed == 0 else 1


def _expand(paths: list[str]) -> list[str]:
    """Folders stand for the .xml files directly inside them."""
    out = []
    for text in paths:
        folder = Path(text)
        out += [str(p) for p in sorted(folder.glob("*.xml"))] if folder.is_dir() else [text]
    return out


def _import(args: argparse.Namespace) -> int:
    from ovnav.scenes.importer import import_mesh

    category = vocabulary.resolve(args.category)
    if category is None:
        raise UserError(f"--category {args.category!r} is not in the vocabulary; choose one of: "
                        + ", ".join(c.name for c in vocabulary.VOCABULARY))
    try:
        x, y, yaw = (float(v) for v in args.pos.split(","))
    except ValueError:
        raise UserError(f"--pos must be x_m,y_m,yaw_deg such as 1.5,2,90, not {args.pos!r}") from None
    try:
        result = import_mesh(args.file, category, args.out, args.scale, args.name, args.hulls, (x, y, yaw))
    except OSError as err:
        raise UserError(f"cannot write {args.out}: {err.strerror or err}; give --out a writable folder") from None
    relative = result.xml_path.name
    text = (f"wrote {result.xml_path} ({result.size_m[0]:.2f} x {result.size_m[1]:.2f} x {result.size_m[2]:.2f} m, "
            f"{result.hulls} collision hulls) as body {result.body_name!r}\n"
            f"include it from a scene file in {result.xml_path.parent}/ inside <mujoco> (not inside <worldbody>):\n"
            f'  <include file="{relative}"/>\n'
            f"then run: platform scenes check YOUR_SCENE.xml")
    emit({"xml": str(result.xml_path), "body": result.body_name, "size_m": list(result.size_m),
          "hulls": result.hulls, "files": [str(p) for p in result.mesh_files]}, args.json, text)
    return 0
