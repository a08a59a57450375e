#!/usr/bin/env python3
"""The layers of quadtune and the only arrows allowed between them (src/CMakeLists.txt).

Every header under include/quadtune/<layer>/ and every source under src/<layer>/ may include
quadtune headers of its own layer and of the layers below it, and third-party headers its
library links. Run with the source directory; exits 1 and names every include that breaks a rule.
With --self-test it plants an upward include in a copy of one header and checks that it is caught.
"""
import pathlib
import re
import shutil
import sys
import tempfile

BELOW = {
    "core": [],
    "plant": ["core"],
    "runtime": ["core"],
    "sim": ["core", "plant", "runtime"],
    "tune": ["core", "plant", "runtime", "sim"],
    "io": ["core", "plant", "runtime", "sim", "tune"],
    "report": ["core", "plant", "runtime", "sim", "tune", "io"],
    "workflow": ["core", "plant", "runtime", "sim", "tune", "io", "report"],
    "cli": ["core", "plant", "runtime", "sim", "tune", "io", "report", "workflow"],
}
# Third-party headers a layer may include (the standard library is allowed everywhere). The runtime
# is what a vehicle links: Eigen and nlohmann-json only. MPI stays in the command line (cli/mpi_module,
# loaded with dlopen by cli/mpi_world).
THIRD_PARTY = {
    "core": ["Eigen", "nlohmann", "sys", "unistd.h", "fcntl.h"],  # POSIX: stat before reading a file
    "plant": ["Eigen", "nlohmann", "cvode", "nvector", "sundials", "sunlinsol", "sunmatrix", "sunnonlinsol"],
    "runtime": ["Eigen", "nlohmann"],
    "sim": ["Eigen", "nlohmann"],
    "tune": ["Eigen", "nlohmann", "ceres", "nlopt.h", "nlopt.hpp"],
    "io": ["Eigen", "nlohmann", "nlopt.h", "sys", "unistd.h", "fcntl.h"],
    "report": ["Eigen", "nlohmann", "sys", "unistd.h"],
    "workflow": ["Eigen", "nlohmann"],
    "cli": ["Eigen", "nlohmann", "CLI", "cli", "csignal", "unistd.h", "sys", "mpi.h", "dlfcn.h"],
}
INCLUDE = re.compile(r'^\s*#\s*include\s*[<"]([^>"]+)[>"]')


def layer_of(path: pathlib.Path, root: pathlib.Path):
    rel = path.relative_to(root).parts
    if rel[0] == "include" and len(rel) > 2 and rel[1] == "quadtune":
        return rel[2]
    if rel[0] == "src" and len(rel) > 1:
        return rel[1]
    return None


def is_standard(header: str) -> bool:
    return "/" not in header and "." not in header or header in {"cmath", "cstdio"}


def violations(root: pathlib.Path):
    found = []
    files = sorted(list((root / "include" / "quadtune").rglob("*.hpp")) + list((root / "src").rglob("*.cc")) +
                   list((root / "src").rglob("*.hpp")))
    for path in files:
        layer = layer_of(path, root)
        if layer is None:
            continue
        if layer not in BELOW:
            found.append(f"{path.relative_to(root)}: folder '{layer}' is not a layer (src/CMakeLists.txt)")
            continue
        for number, line in enumerate(path.read_text().splitlines(), 1):
            m = INCLUDE.match(line)
            if not m:
                continue
            header = m.group(1)
            where = f"{path.relative_to(root)}:{number}"
            if header.startswith("quadtune/"):
                target = header.split("/")[1]
                if target != layer and target not in BELOW[layer]:
                    found.append(f"{where}: layer '{layer}' includes '{header}' of layer '{target}', "
                                 f"which is not below it")
            elif not is_standard(header):
                top = header.split("/")[0]
                if top not in THIRD_PARTY[layer] and header not in THIRD_PARTY[layer]:
                    found.append(f"{where}: layer '{layer}' includes the third-party header '{header}'")
    return found


def self_test(root: pathlib.Path) -> int:
    with tempfile.TemporaryDirectory() as tmp:
        copy = pathlib.Path(tmp)
        shutil.copytree(root / "include", copy / "include")
        shutil.copytree(root / "src", copy / "src")
        planted = copy / "include" / "quadtune" / "runtime" / "controller.hpp"
        planted.write_text('#include "quadtune/sim/closed_loop.hpp"\n' + planted.read_text())
        third = copy / "include" / "quadtune" / "runtime" / "gains.hpp"
        third.write_text("#include <ceres/jet.h>\n" + third.read_text())
        found = violations(copy)
        caught = [v for v in found if "controller.hpp:1" in v or "gains.hpp:1" in v]
        if len(caught) != 2:
            print("self-test: the planted includes were not both caught:", found)
            return 1
    print("self-test: both planted includes caught")
    return 0


def main() -> int:
    root = pathlib.Path(sys.argv[1]).resolve()
    if "--self-test" in sys.argv:
        return self_test(root)
    found = violations(root)
    for v in found:
        print(v)
    print(f"{len(found)} include(s) break the layering")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
