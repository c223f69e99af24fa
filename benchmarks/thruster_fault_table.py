"""The hover with each thruster lost at 10 s, with ideal, detected or no fault knowledge: the table
of docs/faults.md (an outcome table, not a timing).

    python benchmarks/thruster_fault_table.py [--knowledge ideal detected none]
"""

from __future__ import annotations

import argparse
import copy
import tempfile
from pathlib import Path

import numpy as np
import yaml

from uvms_pin.runner import build_simulator

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "configs" / "bluerov2_alpha5_hover_thruster_lost.yaml"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--knowledge", nargs="+", default=["ideal", "detected", "none"])
    args = parser.parse_args(argv)
    base = {"extends": str(EXAMPLE), "faults": [
        {"component": "thruster", "name": "t3", "kind": "off", "start": 10.0}]}
    print("| knowledge | thruster lost at 10 s | largest distance [cm] | largest attitude "
          "change [deg] | distance at the end [cm] |")
    print("| --- | --- | --- | --- | --- |")
    with tempfile.TemporaryDirectory() as tmp:
        for knowledge in args.knowledge:
            for k in range(1, 9):
                raw = copy.deepcopy(base)
                raw["system"] = {"actuators": {"fault_knowledge": knowledge}}
                raw["faults"][0]["name"] = f"t{k}"
                path = Path(tmp) / f"{knowledge}_t{k}.yaml"
                path.write_text(yaml.safe_dump(raw))
                eta = build_simulator(path).run().eta
                distance = np.linalg.norm(eta[:, :3] - eta[0, :3], axis=1)
                attitude = np.degrees(np.abs(eta[:, 3:] - eta[0, 3:]).max())
                print(f"| {knowledge} | t{k} | {100 * distance.max():.1f} | {attitude:.2f} | "
                      f"{100 * distance[-1]:.1f} |", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
