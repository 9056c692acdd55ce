#!/usr/bin/env python3
"""The failing checks of a validated result directory, one per line, sorted.

Reads DIR/validation.json (`keel validate`) and DIR/mujoco_check.json (mujoco_check.py) and
prints a stable name for every check of the carved body that fails, and for every engine
disagreement, so that a known failure can be pinned to exactly what fails
(scripts/crosscheck.sh): a new failure beside a known one is then a failure, not a known one.

Names:
  mass <body> <quantity>          a row of keel's mass check that does not agree
  mass-numpy <body> <quantity>    a row of mujoco_check's own mass properties that does not agree
  rapier verdict                  the carved body fails its scenario in rapier
  rapier margin <name>            the carved body misses its margin
  rapier theory <quantity>        a theory row inside its assumptions that disagrees
  mujoco verdict                  the carved body fails its scenario in MuJoCo
  mujoco <body> <metric>          a comparison of the engines (or of MuJoCo with a theory
                                  row) that fails, for either body

A stand row's quantity names its support edge by direction; the direction is rounded to two
decimals here. A missing or malformed file is an error (exit 2): nothing was checked.

Usage:  python validate/failures.py DIR
"""

import json
import os
import re
import sys


def short(quantity):
    """A theory row's quantity with any direction rounded to two decimals and any point
    dropped: `recoverable_tilt_deg about (0.050, 0.999, 0.000) through (12.10, -2.85) mm`
    becomes `recoverable_tilt_deg about (0.05,1.00)`."""
    m = re.match(r"(.*?) about \(([-\d.]+), ([-\d.]+), [-\d.]+\)", quantity)
    if m:
        return f"{m.group(1)} about ({float(m.group(2)):.2f},{float(m.group(3)):.2f})"
    m = re.match(r"(.*?) \(predicted", quantity)
    return m.group(1) if m else quantity


def failures(directory):
    with open(os.path.join(directory, "validation.json"), encoding="utf-8") as f:
        validation = json.load(f)
    with open(os.path.join(directory, "mujoco_check.json"), encoding="utf-8") as f:
        mj = json.load(f)
    out = []
    for row in validation["mass_check"]["rows"]:
        if not row["agrees"]:
            out.append(f"mass {row['body']} {row['quantity']}")
    for scenario in validation["scenarios"]:
        carved = scenario["carved"]
        if not carved["passed"]:
            out.append("rapier verdict")
        margin = carved.get("margin")
        if margin is not None and not margin["passed"]:
            out.append(f"rapier margin {margin['name']}")
        for row in carved.get("theory", []):
            if not row["agrees"] and row.get("not_applicable") is None:
                out.append(f"rapier theory {short(row['quantity'])}")
    for row in mj.get("mass", {}).get("rows", []):
        if not row["agrees"]:
            out.append(f"mass-numpy {row['body']} {row['quantity']}")
    for scenario in mj["scenarios"]:
        if not scenario["carved"]["mujoco"]["passed"]:
            out.append("mujoco verdict")
        for body in ("solid", "carved"):
            for check in scenario[body]["checks"]:
                if not check["ok"]:
                    out.append(f"mujoco {body} {short(check['metric'])}")
    return sorted(set(out))


def main(argv=None):
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        sys.stderr.write("usage: failures.py DIR\n")
        return 2
    try:
        found = failures(args[0])
    except (OSError, KeyError, TypeError, json.JSONDecodeError) as e:
        sys.stderr.write(f"failures: cannot read the checks of {args[0]}: {e!r}\n")
        return 2
    for name in found:
        print(name)
    return 0


if __name__ == "__main__":
    sys.exit(main())
