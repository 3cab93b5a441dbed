"""Write cablesim's built-in CASPR robots from a checkout of CASPR's model library.

    python tools/caspr_library.py CASPR/data/model_config/models/SCDM/spatial_manipulators \
        [--commit HASH] [--out cablesim/robots]

Each robot is imported with :func:`cablesim.io.caspr.import_caspr` from its CASPR body and
cable files (the files' default cable set), with the reference CASPR's README.txt gives
for it. Only files the importer wrote are replaced, so the hand-written robots are safe.
The built-in files were written from CASPR commit a6971eeb65c4167ac856d147fc37443b07d0010d.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from cablesim.io import caspr

REPOSITORY = "github.com/darwinlau/CASPR"
FOLDER = "data/model_config/models/SCDM/spatial_manipulators"
# cablesim name: (CASPR folder, file prefix, the robot's name as CASPR's models_list.csv gives it)
LIBRARY = {
    "cogiro": ("CoGiRo", "CoGiRo", "CoGiRo"),
    "ipanema1": ("IPAnema_1", "IPAnema_1", "IPAnema 1"),
    "ipanema2": ("IPAnema_2", "IPAnema_2", "IPAnema 2"),
    "caroca": ("CAROCA", "CAROCA", "CAROCA"),
    "fast": ("FAST", "FAST", "FAST"),
    "robocrane": ("NIST_ROBOCRANE", "NIST_RoboCrane", "NIST RoboCrane"),
    "segesta": ("SEGESTA", "SEGESTA", "SEGESTA"),
    "cablerobot-simulator": ("The_Cable_Robot_Simulator", "The_Cable_Robot_Simulator",
                             "The Cable Robot Simulator"),
    "acrobot": ("ACROBOT", "ACROBOT", "ACROBOT"),
    "macarm": ("MACARM", "MACARM", "MACARM"),
}


def reference(folder: Path) -> str | None:
    """The paper CASPR's README.txt asks to cite for a model, if it has one."""
    readme = folder / "README.txt"
    if not readme.is_file():
        return None
    lines = [line.strip() for line in readme.read_text(encoding="utf-8").splitlines()]
    cited = [line for line in lines if line and not line.lower().startswith("please cite")]
    return " ".join(cited) or None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("models", type=Path, help=f"CASPR's {FOLDER} folder")
    parser.add_argument("--commit", default="a6971eeb65c4167ac856d147fc37443b07d0010d",
                        help="the CASPR commit the folder is from (written into each file's source)")
    parser.add_argument("--out", type=Path,
                        default=Path(__file__).resolve().parents[1] / "cablesim" / "robots")
    args = parser.parse_args(argv)
    for name, (folder, prefix, title) in LIBRARY.items():
        path = args.models / folder
        bodies, cables = path / f"{prefix}_bodies.xml", path / f"{prefix}_cables.xml"
        model = caspr.read_model(bodies, cables)
        cited = reference(path)
        notes = [f"Reference (CASPR's {folder}/README.txt): {cited}" if cited
                 else f"CASPR gives no reference for {title}."]
        text = caspr.import_caspr(
            bodies, cables, name=name,
            description=f"{title}: {len(model.cables)} cables, {model.mass:g} kg platform "
                        "(CASPR model library)",
            source=f"CASPR ({REPOSITORY}, commit {args.commit[:12]}), {FOLDER}/{folder}/: "
                   f"{bodies.name}, {cables.name}",
            notes=notes,
        )
        written = caspr.write_robot_file(text, args.out / f"{name}.toml")
        print(f"{name:<22} {written}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
