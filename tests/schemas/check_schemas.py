#!/usr/bin/env python3
"""Validates every shipped file against its JSON Schema (draft 2020-12, python3-jsonschema), and
checks that the schema and the real loader (the quadtune binary) both refuse out-of-range values.

usage: check_schemas.py SOURCE_DIR [QUADTUNE_BINARY]
Without the binary only the shipped files and the schema side of the rejections are checked."""
import copy
import glob
import json
import os
import shutil
import subprocess
import sys
import tempfile

from jsonschema import Draft202012Validator


def load(path):
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def main():
    src = os.path.abspath(sys.argv[1])
    binary = sys.argv[2] if len(sys.argv) > 2 else None
    schemas = {}
    for name in ("airframe", "gainset", "problem", "disturbance_set", "requirements"):
        schema = load(os.path.join(src, "schemas", name + ".schema.json"))
        Draft202012Validator.check_schema(schema)
        schemas[name] = Draft202012Validator(schema)
    failures = 0

    def errors(kind, data):
        return sorted(schemas[kind].iter_errors(data), key=lambda e: list(e.absolute_path))

    shipped = [("problem", p) for p in sorted(glob.glob(os.path.join(src, "problems", "*.json")))]
    shipped += [("airframe", p) for p in sorted(glob.glob(os.path.join(src, "problems", "airframes", "*.json")))]
    shipped += [("gainset", p) for p in sorted(glob.glob(os.path.join(src, "problems", "gainsets", "*.json")))]
    shipped += [("gainset", p) for p in sorted(glob.glob(os.path.join(src, "results", "*", "gains.json")))]
    shipped += [("disturbance_set", p)
                for p in sorted(glob.glob(os.path.join(src, "problems", "disturbances", "*.json")))]
    shipped += [("requirements", p)
                for p in sorted(glob.glob(os.path.join(src, "problems", "requirements", "*.json")))]
    for kind, path in shipped:
        errs = errors(kind, load(path))
        rel = os.path.relpath(path, src)
        if errs:
            failures += 1
            for e in errs[:5]:
                print(f"FAIL {rel} ({kind}): /{'/'.join(map(str, e.absolute_path))}: {e.message[:200]}")
        else:
            print(f"ok   {rel} against {kind}.schema.json")

    # Out-of-range values: (description, file kind, file, JSON path, value, schema must refuse).
    gain = ["channels", "roll"]
    cases = [
        ("gain set lambda = 0", "gainset", "gainsets/paper_nntsmc.json", gain + ["lambda"], 0.0, True),
        ("gain set exponent = 1", "gainset", "gainsets/paper_nntsmc.json", gain + ["exponent"], 1.0, True),
        ("gain set kappa = -1", "gainset", "gainsets/paper_nntsmc.json", gain + ["kappa"], -1.0, True),
        ("gain set c_min = 0", "gainset", "gainsets/paper_nntsmc.json", gain + ["c_min"], 0.0, True),
        ("gain set tilt_cos_floor = 0.05", "gainset", "gainsets/paper_nntsmc.json",
         ["structure", "tilt_cos_floor"], 0.05, True),
        ("airframe mass_kg = 0", "airframe", "airframes/paper.json", ["mass_kg"], 0.0, True),
        ("airframe motor_time_constant_s = 2", "airframe", "airframes/paper.json",
         ["rotors", "motor_time_constant_s"], 2.0, True),
        ("airframe aerodynamics rotor_drag_kg_per_rad = -1e-5", "airframe", "airframes/paper.json",
         ["aerodynamics", "rotor_drag_kg_per_rad"], -1e-5, True),
        ("problem duration_s = 0", "problem", "paper.json", ["flight", "duration_s"], 0.0, True),
        ("problem cvode_rtol = 0.1", "problem", "paper.json", ["flight", "integrator", "cvode_rtol"], 0.1, True),
        ("problem rk4_substeps = 0", "problem", "paper.json", ["flight", "integrator", "rk4_substeps"], 0, True),
        ("problem max_tilt_rad = 4", "problem", "paper.json", ["flight", "crash_limits", "max_tilt_rad"], 4.0, True),
        ("problem scenario mass_error = 0.95", "problem", "paper.json", ["scenario", "mass_error"], 0.95, True),
        # A rule between values that a schema cannot state: only the loader refuses it.
        ("gain set Gamma dt < 2 but Gamma dt (1 + sigma) >= 2", "gainset", "gainsets/paper_nntsmc.json",
         None, None, False),
    ]
    for desc, kind, rel, path, value, schema_refuses in cases:
        original = load(os.path.join(src, "problems", rel))
        data = copy.deepcopy(original)
        if path is None:  # the Gamma rule: sigma = 1, Gamma dt = 1.5
            dt = 1.0 / data["control_rate_hz"]
            data["channels"]["roll"]["sigma"] = 1.0
            data["channels"]["roll"]["Gamma"] = 1.5 / dt
        else:
            node = data
            for key in path[:-1]:
                node = node[key]
            assert path[-1] in node, (rel, path)
            node[path[-1]] = value
        refused = bool(errors(kind, data))
        if refused != schema_refuses:
            failures += 1
            print(f"FAIL {desc}: the schema {'refuses' if refused else 'accepts'} it")
        else:
            print(f"ok   {desc}: the schema {'refuses' if refused else 'accepts (cannot express the rule)'}")
        if binary is None:
            continue
        with tempfile.TemporaryDirectory() as tmp:
            shutil.copytree(os.path.join(src, "problems"), os.path.join(tmp, "problems"))
            with open(os.path.join(tmp, "problems", rel), "w", encoding="utf-8") as f:
                json.dump(data, f, indent=2)
            run = subprocess.run([binary, "simulate", "--problem", os.path.join(tmp, "problems", "paper.json"),
                                  "--quiet", "--no-figures", "--duration", "0.01", "--out", os.path.join(tmp, "out")],
                                 capture_output=True, text=True, timeout=300)
            message = (run.stderr.strip().splitlines() or [""])[-1][:160]
            if run.returncode != 2:
                failures += 1
                print(f"FAIL {desc}: quadtune exited {run.returncode}, expected 2: {message}")
            else:
                print(f"ok   {desc}: quadtune refuses it (exit 2): {message}")

    print(f"{failures} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
