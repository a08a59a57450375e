#!/usr/bin/env python3
"""Mutation check of the control laws: plants one wrong sign, exponent, factor or operand at a time in
the law headers (include/quadtune/runtime/), rebuilds the runtime test binaries, runs them, restores
the header, and prints caught/planted.

  scripts/mutate_laws.py [--build-dir DIR] [--full] [--only SUBSTRING]

A mutant is caught when a test binary fails; one that does not compile is reported as invalid and
not counted. By default each mutant is run
against test_law_equations, test_flatness and test_se3_law (the hand-computed one-step tests,
linked with the runtime layer only, so a rebuild takes seconds); with --full, a mutant that survives it is also run against
test_controller_runtime and test_closed_loop (these link the whole stack: a rebuild takes minutes).
The build directory must already be configured (scripts/run.sh and scripts/test.sh configure build/). Exit status 0 when
every mutant is caught, 1 otherwise.
"""
import argparse
import os
import pathlib
import signal
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
RT = "include/quadtune/runtime/"
N, B, O, M, C = RT + "nntsmc_law.hpp", RT + "baseline_laws.hpp", RT + "outer_loop.hpp", RT + "mixer.hpp", RT + "channel_law.hpp"
F, S = RT + "flatness.hpp", RT + "se3_law.hpp"

# (file, original text, mutated text, description); the original text must occur exactly once.
MUTANTS = [
    # NN-TSMC: surfaces and control (paper eqs. 32, 36, 42, 50)
    (N, "floored_power(e, a - T(1.0), g(error_floor))", "floored_power(e, a, g(error_floor))", "tsm exponent a-1 -> a"),
    (N, "floored_power(e, a - T(1.0), g(error_floor)) * e_dot", "floored_power(e, a - T(1.0), g(error_floor)) * e",
     "tsm equivalent control: e_dot -> e"),
    (N, "k = e_dot + g(beta) * signed_power(e, a,", "k = e_dot - g(beta) * signed_power(e, a,", "tsm surface sign"),
    (N, "k = e + signed_power(e_dot, T(1.0) / a,", "k = e - signed_power(e_dot, T(1.0) / a,", "ntsm surface sign"),
    (N, "signed_power(e_dot, T(1.0) / a, s_.power_smoothing) / g(beta)", "signed_power(e_dot, a, s_.power_smoothing) / g(beta)",
     "ntsm surface exponent 1/a -> a"),
    (N, "g(beta) * a * signed_power(e_dot, T(2.0) - T(1.0) / a", "g(beta) * signed_power(e_dot, T(2.0) - T(1.0) / a",
     "ntsm: factor a dropped from beta a sig(e_dot)^(2-1/a)"),
    (N, "signed_power(e_dot, T(2.0) - T(1.0) / a, s_.power_smoothing))", "signed_power(e_dot, T(1.0) / a, s_.power_smoothing))",
     "ntsm equivalent-control exponent 2-1/a -> 1/a"),
    (N, "u_eq = c_hat_ * (y.ref_accel - g(beta) * a * signed_power", "u_eq = c_hat_ * (-y.ref_accel - g(beta) * a * signed_power",
     "ntsm: x_d_ddot sign"),
    (N, "u_eq -= w_hat_.dot(phi_);", "u_eq -= w_hat_.dot(phi_f_);", "w_hat^T phi_f in place of w_hat^T phi"),
    (N, "u_eq -= w_hat_.dot(phi_);", "u_eq += w_hat_.dot(phi_);", "sign of w_hat^T phi in the control"),
    (N, "const T u = u_eq - L_hat_ * switching", "const T u = u_eq + L_hat_ * switching", "switching term sign"),
    # NN-TSMC: switching gain (eq. 43)
    (N, "rate = g(rho) * (k + abs_k);", "rate = g(rho) * (abs_k - k);", "paper L law k+|k| -> |k|-k"),
    (N, "rate = g(rho) * (k_dz - g(kappa) * (L_hat_ - g(L0)));", "rate = g(rho) * (k_dz + g(kappa) * (L_hat_ - g(L0)));",
     "leakage L law: kappa sign"),
    (N, "abs_k < g(dead_zone) ? T(0.0) : abs_k", "abs_k < T(0.0) ? T(0.0) : abs_k", "leakage L law: dead zone removed"),
    # NN-TSMC: estimator (eqs. 15-23)
    (N, "void observe_applied(const T& u_applied) override { u_applied_ = u_applied; }",
     "void observe_applied(const T&) override { u_applied_ = this->telemetry().u; }",
     "estimator fed the commanded instead of the applied u"),
    (N, "const T m_n = g(Delta) + x_ddot_f * x_ddot_f + phi_f_.squaredNorm();", "const T m_n = T(1.0);",
     "normalisation m_n removed"),
    (N, "const T m_n = g(Delta) + x_ddot_f * x_ddot_f + phi_f_.squaredNorm();", "const T m_n = g(Delta) + phi_f_.squaredNorm();",
     "x_ddot_f^2 dropped from m_n"),
    (N, "- g(sigma) * (c_hat_ - c_target_)", "+ g(sigma) * (c_hat_ - c_target_)", "c_hat leakage sign flipped"),
    (N, "- g(sigma) * (w_hat_ - w_target_)", "+ g(sigma) * (w_hat_ - w_target_)", "w_hat leakage sign flipped"),
    (N, "const T x_ddot_f = (x_dot_f_ - x_dot_f_last) / T(m_.dt);", "const T x_ddot_f = (y.rate - x_dot_f_) / g(lambda);",
     "biased continuous x_ddot_f = (x_dot - x_dot_f)/lambda"),
    (N, "const T u_hat = c_hat_ * x_ddot_f - w_hat_.dot(phi_f_);", "const T u_hat = c_hat_ * x_ddot_f + w_hat_.dot(phi_f_);",
     "u_hat: sign of w_hat^T phi_f"),
    (N, "const T e_u = u_f_ - u_hat;", "const T e_u = u_hat - u_f_;", "e_u sign"),
    (N, "w_hat_ += step * (-phi_f_ * (e_u / m_n)", "w_hat_ += step * (phi_f_ * (e_u / m_n)", "w_hat gradient sign"),
    (N, "phi_f_ = alpha * phi_f_ + beta_f * phi_;", "phi_f_ = beta_f * phi_f_ + alpha * phi_;", "phi filter: alpha and 1-alpha swapped"),
    (N, "u_f_ = alpha * u_f_ + beta_f * u_applied_;", "u_f_ = alpha * u_f_ + beta_f * u_applied_ * alpha;", "u filter gain"),
    (N, "u_applied_ = -w_hat_.dot(phi_);", "u_applied_ = w_hat_.dot(phi_);", "first tick: sign of the nominal u"),
    (N, "const T alpha = exp(-T(m_.dt) / g(lambda));", "const T alpha = exp(-g(lambda) / T(m_.dt));", "alpha = exp(-lambda/dt)"),
    # the basis (channel_law.hpp)
    (C, "const T zx = x / scale_x, zv = v / scale_v;", "const T zx = x / scale_x, zv = v / scale_x;", "RBF: rate scaled by scale_x"),
    # smc
    (B, "g(c) * e_dot - T(m_.f_nominal)) -", "g(c) * e_dot + T(m_.f_nominal)) -", "smc: f_nom sign"),
    (B, "g(K) * switching(s_.switching, sv", "-g(K) * switching(s_.switching, sv", "smc: switching sign"),
    (B, "(y.ref_accel - g(c) * e_dot - T(m_.f_nominal))", "(y.ref_accel - g(c) * e - T(m_.f_nominal))", "smc: e_dot -> e"),
    # annc
    (B, "- w_hat_.dot(phi_) - g(K) * sv;", "+ w_hat_.dot(phi_) - g(K) * sv;", "annc: sign of w_hat^T phi"),
    (B, "- w_hat_.dot(phi_) - g(K) * sv;", "- w_hat_.dot(phi_) - g(K) * e;", "annc: K s -> K e"),
    (B, "(phi_ * sv - g(sigma) * (w_hat_ - w0_))", "(phi_ * sv + g(sigma) * (w_hat_ - w0_))", "annc: leakage sign"),
    (B, "(phi_ * sv - g(sigma) * (w_hat_ - w0_))", "(-phi_ * sv - g(sigma) * (w_hat_ - w0_))", "annc: gradient sign"),
    (B, "(y.ref_accel - g(c) * e_dot) - w_hat_", "(y.ref_accel + g(c) * e_dot) - w_hat_", "annc: c e_dot sign"),
    # pid
    (B, "const T rate_sp = y.ref_rate - g(kp) * e;", "const T rate_sp = y.ref_rate + g(kp) * e;", "pid: outer P sign"),
    (B, "const T rate_error = rate_sp - y.rate;", "const T rate_error = y.rate - rate_sp;", "pid: rate error sign"),
    (B, "integral_ + T(m_.dt) * rate_error", "integral_ + rate_error", "pid: integral without dt"),
    (B, "(T(1.0) - alpha) * (rate_error - last_rate_error_)", "(T(1.0) - alpha) * (last_rate_error_ - rate_error)",
     "pid: derivative sign"),
    (B, "y.ref_accel - T(m_.f_nominal) + g(kp_rate)", "y.ref_accel + T(m_.f_nominal) + g(kp_rate)", "pid: f_nom sign"),
    (B, "g(kd_rate) * d_filtered_", "g(ki_rate) * d_filtered_", "pid: kd -> ki"),
    # outer loop
    (O, "accel_d(0) - k(kp) * e(0)", "accel_d(0) + k(kp) * e(0)", "outer loop: kp sign (x)"),
    (O, "- k(kd) * e_dot(1)", "- k(kd) * e(1)", "outer loop: e_dot -> e (y)"),
    (O, "accel_d(2) + T(g_));", "accel_d(2) - T(g_));", "outer loop: gravity sign"),
    (O, "(a(0) * sy - a(1) * cy) / norm", "(a(0) * cy - a(1) * sy) / norm", "outer loop: roll from the wrong yaw components"),
    (O, "atan2(a(0) * cy + a(1) * sy, a(2))", "atan2(a(0) * cy - a(1) * sy, a(2))", "outer loop: pitch yaw-term sign"),
    (O, "- T(2.0) * z * w * out_.rate", "+ T(2.0) * z * w * out_.rate", "command filter: damping sign"),
    (O, "w * w * (cmd - out_.angle)", "w * (cmd - out_.angle)", "command filter: omega^2 -> omega"),
    (O, "out_.angle += T(dt_) * out_.rate;", "out_.angle += T(dt_) * out_.accel;", "command filter: integrates accel"),
    # flat-output feedforward (docs/controller.md §7.2): the outer loop's flat path and the flatness map
    (O, "out.rate(i) = ref.euler_rate(i) + delta.rate(i);", "out.rate(i) = ref.euler_rate(i) - delta.rate(i);",
     "feedforward: sign of the filtered correction's rate"),
    (O, "filter(k, cmd - ref_angle);", "filter(k, ref_angle - cmd);", "feedforward: correction sign"),
    (O, "out.accel(i) = ref.euler_accel(i) + delta.accel(i);", "out.accel(i) = delta.accel(i);",
     "feedforward: reference angular acceleration dropped"),
    (O, "desired_acceleration(k, zero, zero, accel_d);", "desired_acceleration(k, zero, zero, -accel_d);",
     "feedforward: sign of the reference acceleration"),
    (F, "const Eigen::Matrix<T, 3, 1> bd = c - yaw_rate * e3_cross(b);", "const Eigen::Matrix<T, 3, 1> bd = c + yaw_rate * e3_cross(b);",
     "flatness: yaw-rate term sign in b_dot"),
    (F, "rotate_minus_yaw(cy, sy, a_ddot) - yaw_rate * e3_cross(c)", "rotate_minus_yaw(cy, sy, a_ddot) + yaw_rate * e3_cross(c)",
     "flatness: psi_dot e3 x c sign in b_ddot"),
    (F, "- yaw_accel * e3_cross(b)", "+ yaw_accel * e3_cross(b)", "flatness: psi_ddot term sign"),
    (F, "const T N = b(2) * bd(0) - b(0) * bd(2);", "const T N = b(2) * bd(0) + b(0) * bd(2);", "flatness: theta_dot numerator sign"),
    (F, "const T P = b(1) * rho_dot - rho * bd(1);", "const T P = rho * bd(1) - b(1) * rho_dot;", "flatness: phi_dot sign"),
    (F, "(N_dot * D - N * D_dot) / (D * D)", "(N_dot * D + N * D_dot) / (D * D)", "flatness: theta_ddot quotient rule sign"),
    (F, "- rho_dot * rho_dot / rho", "+ rho_dot * rho_dot / rho", "flatness: rho_ddot sign"),
    (F, "out(0) += -ct * d(1) * d(2);", "out(0) += ct * d(1) * d(2);", "flatness: W_dot sign (body x)"),
    (F, "return {rate(0) - st * rate(2),", "return {rate(0) + st * rate(2),", "flatness: W(eta) sign"),
    (F, "return {c * v(0) + s * v(1), -s * v(0) + c * v(1), v(2)};", "return {c * v(0) - s * v(1), s * v(0) + c * v(1), v(2)};",
     "flatness: rotates by +psi instead of -psi"),
    (F, "sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf,", "sp * ct, sp * st * sf - cp * cf, sp * st * cf - cp * sf,",
     "rotation_zyx: wrong entry"),
    (F, "const Eigen::Matrix<T, 3, 1> c = rotate_minus_yaw(cy, sy, a_dot);", "const Eigen::Matrix<T, 3, 1> c = rotate_minus_yaw(cy, sy, Eigen::Matrix<T, 3, 1>(-a_dot));",
     "flatness: jerk sign"),
    # se3 (docs/controller.md §8.1; Lee, Leok & McClamroch 2010)
    (S, "out.e_R = T(0.5) * vee<T>(d.R.transpose() * R - RtRd);", "out.e_R = T(0.5) * vee<T>(RtRd - d.R.transpose() * R);", "se3: e_R sign"),
    (S, "out.e_Omega = W - W_d;", "out.e_Omega = W + W_d;", "se3: e_Omega sign"),
    (S, "const Eigen::Matrix<T, 3, 1> W_d = RtRd * d.body_rate;", "const Eigen::Matrix<T, 3, 1> W_d = d.body_rate;",
     "se3: Omega_d without R^T R_d"),
    (S, "hat<T>(W) * W_d - RtRd * d.body_accel", "hat<T>(W) * W_d + RtRd * d.body_accel", "se3: Omega_dot_d sign"),
    (S, "hat<T>(W) * W_d - RtRd * d.body_accel", "hat<T>(W_d) * W - RtRd * d.body_accel", "se3: hat(Omega) Omega_d operands swapped"),
    (S, "+ W.cross(JW) -", "- W.cross(JW) -", "se3: gyroscopic term sign"),
    (S, "out.wrench(0) = T(m_) * a.dot(R.col(2));", "out.wrench(0) = T(m_) * a.norm();", "se3: thrust not projected on R e3"),
    (S, "- kW.cwiseProduct(out.e_Omega)", "- kW.cwiseProduct(out.e_R)", "se3: k_Omega on e_R"),
    (S, "kv(k.outer(derivative), k.outer(derivative), k.channel[0](derivative))",
     "kv(k.outer(proportional), k.outer(derivative), k.channel[0](derivative))", "se3: k_v,x from k_x"),
    (S, "kx(k.outer(proportional), k.outer(proportional), k.channel[0](proportional))",
     "kx(k.outer(proportional), k.outer(proportional), k.outer(proportional))", "se3: vertical k_x from the outer loop"),
    (S, "a(2) += T(g_);", "a(2) -= T(g_);", "se3: gravity sign"),
    (S, "r.jerk.template head<3>() - (kx.cwiseProduct(out.e_v) + kv.cwiseProduct(e_a)) / T(m_);",
     "r.jerk.template head<3>() + (kx.cwiseProduct(out.e_v) + kv.cwiseProduct(e_a)) / T(m_);", "se3: feedback derivative sign in a_dot"),
    (S, "e_a(2) -= T(g_);", "e_a(2) += T(g_);", "se3: gravity sign in the model acceleration"),
    (S, "r.snap.template head<3>() - kx.cwiseProduct(e_a) / T(m_);", "r.snap.template head<3>();",
     "se3: feedback term of a_ddot dropped"),
    (S, "S << T(0.0), -v(2), v(1), v(2), T(0.0), -v(0), -v(1), v(0), T(0.0);",
     "S << T(0.0), v(2), -v(1), -v(2), T(0.0), v(0), v(1), -v(0), T(0.0);", "se3: hat transposed"),
    (S, "return {S(2, 1), S(0, 2), S(1, 0)};", "return {S(1, 2), S(0, 2), S(1, 0)};", "se3: vee reads the wrong entry"),
    (S, "J_.template cast<T>().cwiseProduct(feedforward)", "J_.template cast<T>().cwiseProduct(-feedforward)",
     "se3: feedforward moment sign"),
    (M, "allocate_into(U, out);\n    return out;\n  }\n\n  const", "allocate_into(Eigen::Matrix<T, 4, 1>(T(2.0) * U), out);\n    return out;\n  }\n\n  const",
     "mixer: allocate scales the wrench"),
    # mixer
    (M, "U(0) = u(0) / tilt;", "U(0) = u(0) * tilt;", "mixer: tilt compensation multiplies"),
    (M, "out.virtual_input_applied(0) *= tilt;", "out.virtual_input_applied(0) /= tilt;", "mixer: applied u_z divided by tilt"),
    (M, "omega2(i) += U(j) * P(inverse_(i, j));", "omega2(i) += U(j) * P(inverse_(j, i));", "mixer: transposed inverse"),
    (M, "if (tilt < T(tilt_cos_floor_)) {", "if (tilt > T(tilt_cos_floor_)) {", "mixer: floor as a ceiling"),
    (M, "omega2_applied(j) * P(allocation_(i, j))", "omega2(j) * P(allocation_(i, j))", "mixer: applied = unclipped"),
    (M, "T tilt = cos(roll) * cos(pitch);", "T tilt = cos(roll) * cos(roll);", "mixer: tilt from roll twice"),
]


def run(cmd, timeout):
    try:
        return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=timeout).returncode
    except subprocess.TimeoutExpired:
        return -1


def caught_by(build, targets):
    """The first of `targets` that fails to build or to pass, or None."""
    for t in targets:
        if run(["cmake", "--build", str(build), "--target", t, "-j2"], 3600) != 0:
            return t + " (build)"
        if run([str(build / "tests" / t), "--gtest_brief=1"], 1800) != 0:
            return t
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build-dir", default=str(ROOT / "build"))
    ap.add_argument("--full", action="store_true", help="run survivors against the closed-loop test binaries too")
    ap.add_argument("--only", default="", help="plant only the mutants whose description contains this")
    args = ap.parse_args()
    build = pathlib.Path(args.build_dir).resolve()
    # A TERM or HUP (a timeout, a closed terminal) must still restore the header: turn it into an exception.
    def interrupted(signum, frame):
        raise KeyboardInterrupt(f"signal {signum}")

    for sig in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, interrupted)
    fast = ["test_law_equations", "test_flatness", "test_se3_law"]
    slow = ["test_controller_runtime", "test_closed_loop"]

    mutants = [m for m in MUTANTS if args.only in m[3]]
    for f, old, new, what in mutants:  # every edit must apply exactly once
        n = (ROOT / f).read_text().count(old)
        if n != 1:
            sys.exit(f"mutant '{what}': the original text occurs {n} times in {f}")
    if caught_by(build, fast) is not None:
        sys.exit("the unmutated laws fail test_law_equations: fix that first")

    caught, survivors, invalid = 0, [], []
    for i, (f, old, new, what) in enumerate(mutants, 1):
        path = ROOT / f
        original = path.read_text()
        stat = path.stat()
        start = time.time()
        try:
            path.write_text(original.replace(old, new, 1))
            by = caught_by(build, fast)
            if by is None and args.full:
                by = caught_by(build, slow)
        finally:
            path.write_text(original)
            if not args.full:
                # Only test_law_equations saw the mutant: give the header back its time stamp, so the
                # libraries built from the original are not rebuilt (that object is rebuilt below).
                os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns))
                # The test binaries were built from the mutant and are now newer than the header:
                # rebuild them for the next mutant, which may sit in a header one of them does not include.
                for t in fast:
                    (ROOT / "tests/runtime" / (t + ".cc")).touch()
        print(f"[{i:2d}/{len(mutants)}] {('INVALID ' if by.endswith('(build)') else 'caught  ') if by else 'SURVIVED'} {what:60s} {by or '':28s} {time.time() - start:5.1f} s",
              flush=True)
        if by and by.endswith("(build)"):
            invalid.append(what)
        elif by:
            caught += 1
        else:
            survivors.append(what)
    for t in ("test_law_equations", "test_flatness", "test_se3_law"):  # their objects were built from the last mutant
        (ROOT / "tests/runtime" / (t + ".cc")).touch()
    caught_by(build, fast + (slow if args.full else []))  # rebuild from the restored headers
    planted = len(mutants) - len(invalid)
    print(f"caught/planted: {caught}/{planted}" + (f" ({len(invalid)} did not compile: {invalid})" if invalid else ""))
    for s in survivors:
        print("  survived:", s)
    return 0 if caught == planted and not invalid else 1


if __name__ == "__main__":
    sys.exit(main())
