#!/usr/bin/env python3
"""The checked-in schema of a file format is what `quadtune schema` generates from the loader's
format table, byte for byte.

usage: check_generated.py SOURCE_DIR QUADTUNE_BINARY FORMAT"""
import difflib
import os
import subprocess
import sys


def main():
    src, binary, kind = os.path.abspath(sys.argv[1]), sys.argv[2], sys.argv[3]
    rel = os.path.join("schemas", kind + ".schema.json")
    run = subprocess.run([binary, "schema", "--format", kind], capture_output=True, timeout=60)
    if run.returncode != 0:
        print(f"FAIL quadtune schema --format {kind} exited {run.returncode}: {run.stderr.decode()[:300]}")
        return 1
    with open(os.path.join(src, rel), "rb") as f:
        checked_in = f.read()
    if run.stdout == checked_in:
        print(f"ok   {rel} is what `quadtune schema --format {kind}` generates")
        return 0
    print(f"FAIL {rel} differs from what the loader's format table generates. If the change to the table "
          f"is meant, regenerate it from the source directory:\n"
          f"    ./build/quadtune schema --format {kind} --out {rel} --force\n"
          f"and check it in with the change. The difference (checked in -> generated):")
    diff = difflib.unified_diff(checked_in.decode().splitlines(), run.stdout.decode().splitlines(),
                                rel, "generated", lineterm="", n=2)
    for i, line in enumerate(diff):
        if i == 60:
            print("    ...")
            break
        print("    " + line)
    return 1


if __name__ == "__main__":
    sys.exit(main())
