"""The sign law's limit cycle with actuator lag and delay: prediction against the FMUs on a grid
(docs/chattering.md), with the worst relative error inside the validity range.

    python build_fmu.py                                  # the FMUs of this checkout
    python examples/chattering_check.py [FMU_DIR]        # default: the FMUs shipped in the package

Each run: the paper's vehicle or R = 1.5 m, v = 2 m/s, a straight line, no disturbance, 40
predicted periods, measured over the last half (ism_controller.chattering_prediction).
"""
from __future__ import annotations

import json
import sys
from dataclasses import replace

from cosim.experiments.scenario import Scenario, run_loop
from cosim.experiments.chattering import measure_result
from ism_controller.chattering_prediction import predict_limit_cycle
from ism_controller.design import DesignParameters, suggest_design

VEHICLES = {"paper": DesignParameters(), "R1.5-v2": suggest_design(1.5, 2.0, 0.2, 0.05).design}
TAUS = (0.0, 0.01, 0.03, 0.1)
DELAYS = (0.0, 0.01, 0.03)
STEPS = (1e-3, 4e-3)
FIELDS = ("switching_rate", "amplitude_theta_tilde", "amplitude_y_tilde", "amplitude_sigma")


def main(fmu_dir=None) -> None:
    worst = (0.0, None)
    print("vehicle   tau    Delta  h      ordering      rate meas/pred   max rel. error  "
          "tolerance  valid")
    for name, d in VEHICLES.items():
        for tau in TAUS:
            for delay in DELAYS:
                if tau + delay == 0:
                    continue
                for h in STEPS:
                    for ordering in ("gauss-seidel", "jacobi"):
                        p = predict_limit_cycle(d, v=d.v, R=d.R, tau_omega=tau,
                                                delay_omega=delay, h=h, ordering=ordering)
                        t_end = 40 * p.period
                        line = json.dumps({"start": [0, 0, 0],
                                           "segments": [{"line": 1.2 * d.v * t_end + 1}]})
                        s = replace(Scenario(), R=d.R, v=d.v, d1_bar=d.d1_bar, d2_bar=d.d2_bar,
                                    p=d.p, q=d.q, tau_omega=tau, delay_omega=delay,
                                    disturbance="none", path=line, h=h, ordering=ordering,
                                    t_end=t_end, initial_errors=((0.01, 0.0),))
                        m = measure_result(run_loop(s, fmu_dir))
                        err = max(abs(getattr(p, f) / getattr(m, f) - 1) for f in FIELDS)
                        if p.valid and err > worst[0]:
                            worst = (err, (name, tau, delay, h, ordering))
                        print(f"{name:<9} {tau:<6g} {delay:<6g} {h:<6g} {ordering:<13} "
                              f"{m.switching_rate:7.4g}/{p.switching_rate:<7.4g}  {err:14.3f}  "
                              f"{p.tolerance:9.3f}  {p.valid}", flush=True)
    print(f"worst relative error inside the validity range: {worst[0]:.3f} at {worst[1]}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
