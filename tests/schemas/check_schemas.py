#!/usr/bin/env python3
"""Validates every shipped file against its JSON Schema (draft 2020-12, python3-jsonschema), and
probes every numeric range the schemas state against the real loader (the quadtune binary).

usage: check_schemas.py SOURCE_DIR [QUADTUNE_BINARY]

The probes walk each shipped file alongside its schema (following $ref, allOf and the if/then
cases that apply). For every range a schema gives a number of a shipped file (minimum, maximum,
exclusiveMinimum, exclusiveMaximum), a copy of the file gets a value just beyond the bound (the
next double, or the next integer) or at an exclusive bound: the schema and `quadtune schema --check`
must both refuse it, the loader naming the value's JSON pointer. A value at an inclusive bound must
be accepted by the schema, and by the loader unless a rule between values (which a schema cannot
state; CROSS_RULES below) refuses it. Each range is probed once, at the first value it applies
to. Kinds of disturbance no shipped file uses are added to copies of shipped files (SYNTHETIC
below), so that every range a schema states is probed: a range no file reaches is a failure. The
loader runs on two copies of the tree in parallel. Without the binary only the shipped files and
the schema side are checked."""
import concurrent.futures
import copy
import glob
import json
import math
import os
import queue
import shutil
import subprocess
import sys
import tempfile

from jsonschema import Draft202012Validator

KINDS = ("airframe", "gainset", "problem", "disturbance_set", "requirements")
BOUNDS = ("minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum")


def load(path):
    with open(path, encoding="utf-8") as f:
        return json.load(f)


# One of each kind of disturbance, requirement and distribution that no shipped file uses, added to
# a copy of a shipped file: (kind, shipped file, edit).
EXTRA_DISTURBANCES = [
    {"type": "external_load", "quantity": "force", "frame": "world", "amplitude": [0.1, 0, 0], "profile": "sine",
     "frequency_radps": 1.0, "phase_rad": 0.0},
    {"type": "external_load", "quantity": "torque", "frame": "body", "amplitude": [0, 0, 0.01], "profile": "step",
     "start_s": 1.0},
    {"type": "gust", "amplitude_mps": [1, 0, 0], "length_m": 10.0, "airspeed_mps": 5.0, "start_s": 1.0},
    {"type": "dryden", "severity": "light", "altitude_m": 10.0, "airspeed_mps": 5.0, "heading_rad": 0.0,
     "duration_s": 10.0, "sample_rate_hz": 100.0},
    {"type": "motor_fault", "motor": 2, "start_s": 1.0, "efficiency": 0.9, "ramp_s": 0.5},
    {"type": "thrust_decay", "loss_per_s": 0.01},
    {"type": "sensor", "quantity": "attitude", "noise_std": [0.001, 0.001, 0.001], "bias": [0, 0, 0],
     "sample_rate_hz": 500.0, "delay_ticks": 1},
    {"type": "sensor", "quantity": "position", "noise_std": [0, 0, 0], "bias": [0, 0, 0], "sample_rate_hz": 100.0,
     "delay_ticks": 0, "random_walk_per_sqrt_s": [0.01, 0.01, 0.01]},
    {"type": "command_delay", "delay_ticks": 2},
    {"type": "motor_time_constant", "scale": [1.0, 1.1, 0.9, 1.0]},
]


def with_every_disturbance_and_requirement(problem):
    problem["scenario"]["disturbances"] += copy.deepcopy(EXTRA_DISTURBANCES)
    problem["scenario"].update({"com_offset_m": [0.001, 0.0, 0.0], "arm_scale": 1.0, "thrust_coefficient_scale": 1.0,
                                "torque_coefficient_scale": 1.0, "motor_time_constant_scale": 1.0,
                                "mass_scale": 1.15, "inertia_scale": [1.0, 1.1, 0.9]})
    # The optional keys no shipped problem uses: a ground, training scenarios from a set, a risk measure.
    problem["flight"]["crash_limits"]["ground_z_m"] = -100.0
    problem["tuning"]["training_scenarios"] = {"set": "disturbances/severe_world.json", "count": 8}
    problem["tuning"]["cost"]["aggregate"] = {"measure": "cvar", "alpha": 0.8}
    problem["validation"]["requirements"] += [
        {"metric": "rms_error.roll", "percentile": 100, "max": 0.5},
        {"metric": "control_effort_rms.u_yaw_Nm", "percentile": 0.5, "max": 1e9},
        {"metric": "failure_probability", "confidence": 0.95, "max": 0.5},
    ]


def with_every_distribution(dset):
    generator = next(e for e in dset["entries"] if e["type"] == "monte_carlo")
    generator["parameters"].append({"path": "/mass_error", "distribution": {"type": "normal", "mean": 0.05, "std": 1e-4}})
    dset["entries"].append({"type": "scenario", "scenario": {
        "name": "every_load", "seed": 1, "mass_error": 0.0, "inertia_error": 0.0,
        "com_offset_m": [0.0, 0.0, 0.001], "arm_scale": 1.0, "thrust_coefficient_scale": 1.0,
        "torque_coefficient_scale": 1.0, "motor_time_constant_scale": 1.0,
        "mass_scale": 1.15, "inertia_scale": [1.0, 1.1, 0.9],
        "disturbances": copy.deepcopy(EXTRA_DISTURBANCES[:2])}})
    generator["template"].update({"mass_scale": 1.0, "inertia_scale": [1.0, 1.0, 1.0]})


def with_evidence(requirements):
    requirements["requirements"].append({"metric": "failure_probability", "confidence": 0.95, "max": 0.5})


SYNTHETIC = [
    ("problem", os.path.join("problems", "x500_figure_eight.json"), with_every_disturbance_and_requirement),
    ("disturbance_set", os.path.join("problems", "disturbances", "mild.json"), with_every_distribution),
    ("requirements", os.path.join("problems", "requirements", "paper_strict.json"), with_evidence),
]


# The rules between values (which a schema cannot state) the loaders check, by a fragment of their
# message. A value at an inclusive bound may be refused by one of these and by nothing else: any other
# refusal is a range of the loader the schema does not state.
CROSS_RULES = [
    "gives Gamma * dt * (1 + sigma)",                # eq. (23) stable at the control rate
    "must lie in [L_min, L_max]", "must be >= L_min", "must be greater than c_min", "the nominal c*",
    "the command filter needs",                      # position mode's command filter at the rate
    "differs from the gain set's control_rate_hz",
    "the first waypoint must be at time 0", "waypoint times must increase strictly",
    "must be [min, max] with min <= max",
    "cannot hover: thrust-to-weight", "triangle inequality", "must be greater than speed_min_radps",
    "duration_s * sample_rate_hz must be at most",
    "a second time",                                 # a requirement stated twice
    "is not a crash count",                          # crashed_scenarios: a whole number of scenarios
    "has no monte_carlo entry",                      # training from a set: it needs a generator
    "must be below flight.duration_s",               # comparison.window_start_s within the flight
]


def probe_documents(src):
    """(kind, file, content) of every shipped file, then of the synthetic copies."""
    docs = [(kind, os.path.relpath(path, src), load(path)) for kind, path in shipped_files(src)]
    for kind, rel, edit in SYNTHETIC:
        data = load(os.path.join(src, rel))
        edit(data)
        docs.append((kind, rel, data))
    return docs


def shipped_files(root):
    files = [("problem", p) for p in sorted(glob.glob(os.path.join(root, "problems", "*.json")))]
    files += [("airframe", p) for p in sorted(glob.glob(os.path.join(root, "problems", "airframes", "*.json")))]
    files += [("gainset", p) for p in sorted(glob.glob(os.path.join(root, "problems", "gainsets", "*.json")))]
    files += [("disturbance_set", p) for p in sorted(glob.glob(os.path.join(root, "problems", "disturbances", "*.json")))]
    files += [("requirements", p) for p in sorted(glob.glob(os.path.join(root, "problems", "requirements", "*.json")))]
    return files


class Schema:
    """One file format's schema, with the subschemas that apply to a value."""

    def __init__(self, schema):
        Draft202012Validator.check_schema(schema)
        self.root = schema
        self.validator = Draft202012Validator(schema)

    def errors(self, data):
        return sorted(self.validator.iter_errors(data), key=lambda e: list(e.absolute_path))

    def applicable(self, node, instance):
        """node and every subschema of it that applies to instance ($ref, allOf, if/then)."""
        out, stack = [], [node]
        while stack:
            s = stack.pop()
            if not isinstance(s, dict):
                continue
            out.append(s)
            if "$ref" in s:
                ref = s["$ref"]
                assert ref.startswith("#/$defs/"), ref
                stack.append(self.root["$defs"][ref[len("#/$defs/"):]])
            stack.extend(s.get("allOf", []))
            if "if" in s and Draft202012Validator(s["if"]).is_valid(instance):
                stack.append(s.get("then", {}))
        return out

    def accepts(self, nodes, value):
        """Whether every one of nodes (the subschemas that apply to a value) accepts value."""
        return all(self.validator.evolve(schema=s).is_valid(value) for s in nodes)

    def ranges(self, instance, path=(), node=None):
        """(path, schema node, bound keyword, every node that applies there) for every bound stated
        on a number of instance."""
        nodes = self.applicable(self.root if node is None else node, instance)
        if isinstance(instance, bool):
            return
        if isinstance(instance, (int, float)):
            for s in nodes:
                for b in BOUNDS:
                    if b in s:
                        yield path, s, b, nodes
        elif isinstance(instance, dict):
            for key, value in instance.items():
                for s in nodes:
                    if key in s.get("properties", {}):
                        yield from self.ranges(value, path + (key,), s["properties"][key])
        elif isinstance(instance, list):
            for i, value in enumerate(instance):
                for s in nodes:
                    if "items" in s:
                        yield from self.ranges(value, path + (i,), s["items"])


def stated_ranges(schema, where="#"):
    """Every (schema location, bound keyword) the schema states."""
    if isinstance(schema, dict):
        for b in BOUNDS:
            if b in schema:
                yield where, b
        for k, v in schema.items():
            yield from stated_ranges(v, where + "/" + k)
    elif isinstance(schema, list):
        for i, v in enumerate(schema):
            yield from stated_ranges(v, where + "/" + str(i))


def locations(schema, where="#"):
    """id(node) -> its location, for the report."""
    out = {}
    if isinstance(schema, dict):
        out[id(schema)] = where
        for k, v in schema.items():
            out.update(locations(v, where + "/" + k))
    elif isinstance(schema, list):
        for i, v in enumerate(schema):
            out.update(locations(v, where + "/" + str(i)))
    return out


def probe_values(node, bound):
    """(value, must be refused) probes of one bound."""
    x = node[bound]
    integer = node.get("type") == "integer"
    if bound == "minimum":
        return [(x - 1 if integer else math.nextafter(x, -math.inf), True), (x, False)]
    if bound == "maximum":
        return [(x + 1 if integer else math.nextafter(x, math.inf), True), (x, False)]
    return [(x, True)]  # an exclusive bound itself


def pointer(path):
    return "".join("/" + str(p).replace("~", "~0").replace("/", "~1") for p in path)


def set_at(data, path, value):
    node = data
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value


class Loader:
    """`quadtune schema --format KIND --check FILE` on copies of problems/, one per worker."""

    def __init__(self, binary, src, tmp, workers=2):
        self.binary = binary
        self.trees = queue.Queue()
        for i in range(workers):
            tree = os.path.join(tmp, f"tree{i}", "problems")
            shutil.copytree(os.path.join(src, "problems"), tree)
            self.trees.put(tree)
        self.workers = workers

    def check(self, kind, rel, data):
        """(exit status, last line of stderr) of loading `data` in place of the shipped file `rel`."""
        tree = self.trees.get()
        path = os.path.join(tree, os.path.relpath(rel, "problems"))
        with open(path, "rb") as f:
            original = f.read()
        try:
            with open(path, "w", encoding="utf-8") as f:
                json.dump(data, f, indent=2)
            run = subprocess.run([self.binary, "schema", "--format", kind, "--check", path],
                                 capture_output=True, text=True, timeout=300)
        finally:
            with open(path, "wb") as f:
                f.write(original)
            self.trees.put(tree)
        return run.returncode, (run.stderr.strip().splitlines() or [""])[-1]

    def check_all(self, jobs):
        """check() of every (kind, rel, data), in order, run by the workers in parallel."""
        with concurrent.futures.ThreadPoolExecutor(self.workers) as pool:
            return list(pool.map(lambda job: self.check(*job), jobs))


class Probe:
    """One value at or beyond a bound, in a copy of a document."""

    def __init__(self, kind, rel, data, value_path, value, refuse, where):
        self.kind, self.rel, self.data, self.path, self.refuse = kind, rel, data, value_path, refuse
        self.desc = f"{rel} {pointer(value_path)} = {value!r} ({where})"

    def judge(self, status, message):
        """A failure message, or None: beyond a bound the loader refuses, naming the value's pointer; at
        an inclusive bound it accepts, or refuses for a reason other than the value's range."""
        at = pointer(self.path) + ":"
        range_error = at + " value" in message and ("out of range" in message or "must be an integer" in message)
        if self.refuse and not (status == 2 and at in message):
            return f"the schema refuses it, the loader exits {status}: {message[:200]}"
        if not self.refuse and status != 0 and (status != 2 or range_error):
            return f"the schema accepts it, the loader exits {status}: {message[:200]}"
        if not self.refuse and status == 2 and not any(rule in message for rule in CROSS_RULES):
            return (f"the schema accepts it, the loader refuses it for a reason that is not a known rule between "
                    f"values (a range the schema does not state? else add the rule to CROSS_RULES): {message[:200]}")
        return None


def collect_probes(schemas, src):
    """The probes of every range the schemas give a value of a document, each range once, and the
    schema side of each checked; returns (probes, failures, {kind: probed (location, bound)})."""
    probes, failures, probed = [], 0, {kind: set() for kind in KINDS}
    for kind, rel, original in probe_documents(src):
        schema = schemas[kind]
        where = locations(schema.root)
        if schema.errors(original):
            failures += 1
            print(f"FAIL {rel} as probed: {[e.message[:80] for e in schema.errors(original)[:3]]}")
            continue
        probes.append(Probe(kind, rel, original, (), "unchanged", False, "the document itself"))
        for value_path, node, bound, applicable in list(schema.ranges(original)):
            key = (where[id(node)], bound)
            if key in probed[kind]:
                continue
            probed[kind].add(key)
            for value, refuse in probe_values(node, bound):
                data = copy.deepcopy(original)
                set_at(data, value_path, value)
                probe = Probe(kind, rel, data, value_path, value, refuse, f"{bound} of {key[0]}")
                # Only this value differs from the document, which the schema accepts: the subschemas
                # that apply to it decide (a whole-document validation per probe costs 30 times more).
                if schema.accepts(applicable, value) == refuse:
                    failures += 1
                    print(f"FAIL {probe.desc}: the schema {'accepts' if refuse else 'refuses'} it")
                else:
                    probes.append(probe)
    return probes, failures, probed


def probe_ranges(schemas, src, loader):
    probes, failures, probed = collect_probes(schemas, src)
    if loader is not None:
        results = loader.check_all([(p.kind, p.rel, p.data) for p in probes])
        for probe, (status, message) in zip(probes, results):
            problem = probe.judge(status, message) if probe.path else (
                None if status == 0 else f"the loader exits {status}: {message[:200]}")
            if problem:
                failures += 1
                print(f"FAIL {probe.desc}: {problem}")
            elif status == 2 and not probe.refuse:
                print(f"ok   {probe.desc}: accepted by the schema; a rule between values refuses it: {message[:160]}")
            else:
                print(f"ok   {probe.desc}: {'refused' if probe.refuse else 'accepted'} by both")
    for kind in KINDS:
        stated = set(stated_ranges(schemas[kind].root))
        missing = sorted(stated - probed[kind])
        print(f"{kind}: {len(stated & probed[kind])} of {len(stated)} stated bounds probed")
        for location, bound in missing:
            failures += 1
            print(f"FAIL not probed: {kind} {location} {bound} (no file reaches it: extend SYNTHETIC)")
    return failures


def probe_cross_rule(schemas, src, loader):
    """A rule between values a schema cannot state: Gamma dt (1 + sigma) < 2. The schema accepts it
    and only the loader refuses it."""
    rel = os.path.join("problems", "gainsets", "paper_nntsmc.json")
    data = load(os.path.join(src, rel))
    dt = 1.0 / data["control_rate_hz"]
    data["channels"]["roll"]["sigma"] = 1.0
    data["channels"]["roll"]["Gamma"] = 1.5 / dt
    failures = 0
    if schemas["gainset"].errors(data):
        failures += 1
        print("FAIL Gamma dt (1 + sigma) >= 2: the schema refuses it, yet it cannot state the rule")
    if loader is not None:
        status, message = loader.check("gainset", rel, data)
        if status != 2 or "/channels/roll/Gamma" not in message:
            failures += 1
            print(f"FAIL Gamma dt (1 + sigma) >= 2: the loader exits {status}: {message[:200]}")
        else:
            print(f"ok   Gamma dt (1 + sigma) >= 2: the schema accepts it, the loader refuses it: {message[:120]}")
    return failures


def main():
    src = os.path.abspath(sys.argv[1])
    binary = sys.argv[2] if len(sys.argv) > 2 else None
    schemas = {kind: Schema(load(os.path.join(src, "schemas", kind + ".schema.json"))) for kind in KINDS}
    failures = 0
    shipped = shipped_files(src)
    shipped += [("gainset", p) for p in sorted(glob.glob(os.path.join(src, "results", "*", "gains.json")))]
    for kind, path in shipped:
        errs = schemas[kind].errors(load(path))
        rel = os.path.relpath(path, src)
        if errs:
            failures += 1
            for e in errs[:5]:
                print(f"FAIL {rel} ({kind}): /{'/'.join(map(str, e.absolute_path))}: {e.message[:200]}")
        else:
            print(f"ok   {rel} against {kind}.schema.json")
    with tempfile.TemporaryDirectory() as tmp:
        loader = Loader(binary, src, tmp) if binary else None
        failures += probe_ranges(schemas, src, loader)
        failures += probe_cross_rule(schemas, src, loader)
    print(f"{failures} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
