#!/usr/bin/env python3
"""The AVX2 Jet units share no AVX code with the baseline rest of the tool (QUADTUNE_JET_AVX2).

src/CMakeLists.txt compiles only the tuner's Jet instantiations (tune/jet_cost_N.cc) with -mavx2.
An inline function or template instance that such a unit and a baseline unit both define is kept
once by the linker, and which copy wins is up to link order: if the AVX unit's copy of a function the
baseline code calls contained AVX instructions, `simulate` would die of SIGILL on a CPU without AVX2
(and a floating-point one could change the plain flight's bits). This check disassembles every weak
symbol the AVX units share with the other objects and fails on any VEX-encoded instruction in it.
With --expect-avx it also fails when the AVX units hold no 256-bit instruction at all (the flags did
not reach them).

Usage: check_isa_isolation.py BUILD_DIR [--expect-avx] [--self-test]   (every *.o under BUILD_DIR)
"""
import pathlib
import re
import subprocess
import sys

AVX_UNIT = re.compile(r"jet_cost_\d+\.cc\.o$")
WEAK_TYPES = {"W", "V", "u"}
VEX = re.compile(r"^\s*[0-9a-f]+:\s+(v[a-z0-9]+)\s")  # every VEX/EVEX mnemonic starts with 'v'
YMM = re.compile(r"%ymm\d+")


def weak_symbols(obj):
    out = subprocess.run(["nm", "--defined-only", str(obj)], check=True, capture_output=True, text=True).stdout
    symbols = set()
    for line in out.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[1] in WEAK_TYPES:
            symbols.add(parts[2])
    return symbols


def functions(disassembly):
    """{mangled name: [instruction lines]} of `objdump -d` text."""
    result, current = {}, None
    for line in disassembly.splitlines():
        m = re.match(r"^[0-9a-f]+ <(.+)>:$", line)
        if m:
            current = result.setdefault(m.group(1), [])
        elif current is not None and line.strip():
            current.append(line)
    return result


def vex_instructions(lines):
    return [m.group(1) for m in (VEX.match(l) for l in lines) if m]


def leaks(avx_functions, shared):
    """Shared symbols whose AVX-unit copy holds VEX instructions: {symbol: first mnemonics}."""
    found = {}
    for symbol in sorted(shared):
        vex = vex_instructions(avx_functions.get(symbol, []))
        if vex:
            found[symbol] = vex[:3]
    return found


def self_test():
    sample = """
0000000000000000 <_ZN5plainEv>:
   0:\tmovsd  (%rdi),%xmm0
   4:\taddsd  %xmm1,%xmm0
   8:\tret
0000000000000000 <_ZN4wideEv>:
   0:\tvmovupd (%rdi),%ymm0
   4:\tvaddpd %ymm1,%ymm0,%ymm0
   8:\tret
"""
    f = functions(sample)
    assert set(f) == {"_ZN5plainEv", "_ZN4wideEv"}, f
    assert leaks(f, {"_ZN5plainEv"}) == {}, "a baseline function is not a leak"
    assert leaks(f, {"_ZN4wideEv", "_ZN5plainEv"}) == {"_ZN4wideEv": ["vmovupd", "vaddpd"]}, "an AVX one is"
    assert YMM.search("\n".join(f["_ZN4wideEv"])) and not YMM.search("\n".join(f["_ZN5plainEv"]))
    print("check_isa_isolation self-test: ok")


def main(argv):
    if "--self-test" in argv:
        self_test()
        return 0
    build_dir = pathlib.Path(argv[1])
    expect_avx = "--expect-avx" in argv
    objects = sorted(build_dir.rglob("*.o"))
    avx_units = [o for o in objects if AVX_UNIT.search(o.name)]
    others = [o for o in objects if not AVX_UNIT.search(o.name)]
    if not avx_units or not others:
        print(f"check_isa_isolation: no Jet units or no other objects under {build_dir}: build first")
        return 1
    baseline_weak = set().union(*(weak_symbols(o) for o in others))
    failures, wide = [], 0
    for unit in avx_units:
        text = subprocess.run(["objdump", "-d", "--no-show-raw-insn", str(unit)], check=True, capture_output=True,
                              text=True).stdout
        wide += len(YMM.findall(text))
        shared = weak_symbols(unit) & baseline_weak
        found = leaks(functions(text), shared)
        for symbol, vex in found.items():
            failures.append(f"{unit.name}: {symbol} is also defined by a baseline unit and its copy here holds "
                            f"{', '.join(vex)}: keep that code out of the Jet units or out of the baseline ones")
        print(f"{unit.name}: {len(shared)} weak symbols shared with the baseline units, {len(found)} with AVX code")
    if expect_avx and wide == 0:
        failures.append("QUADTUNE_JET_AVX2 is on but the Jet units hold no 256-bit instruction: -mavx2 did not reach them")
    for f in failures:
        print("FAIL " + f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
