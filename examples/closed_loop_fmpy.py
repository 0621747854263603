"""Close the loop IsmController -> DubinsPlant with nothing but fmpy (no project code).

    ism-cosim fmus --out fmus                          # the FMUs the package ships
    python examples/closed_loop_fmpy.py [FMU_DIR]      # default FMU_DIR: fmus/fmi2

This is what an importer does; `cosim.engine.master.run_closed_loop` is the same loop with both
orderings, FMI 3.0, recording and error reporting.
"""
import math
import sys
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


def load(path, name):
    md = read_model_description(path)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
    fmu.instantiate()
    return fmu, {v.name: v.valueReference for v in md.modelVariables}


fmu_dir = Path(sys.argv[1] if len(sys.argv) > 1 else "fmus/fmi2")
ctrl, c = load(str(fmu_dir / "IsmController.fmu"), "controller")
plant, p = load(str(fmu_dir / "DubinsPlant.fmu"), "plant")

# Initial error (y_tilde, theta_tilde) = (-0.5 m, 30 deg) at the start of the paper's path:
# the path starts at (0, 4) heading pi, so the left normal is (0, -1).
plant.setReal([p["x0"], p["y0"], p["theta0"]], [0.0, 4.5, math.pi + math.radians(30)])
plant.setString([p["disturbance"]], ["random"])
for fmu in (ctrl, plant):
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()

h, k = 1e-3, 0
pose_refs = [p["x"], p["y"], p["theta"]]
while True:
    t = k * h                                            # time from an integer counter
    ctrl.setReal([c["x"], c["y"], c["theta"]], plant.getReal(pose_refs))
    omega, v, y_tilde = ctrl.getReal([c["omega"], c["v_cmd"], c["y_tilde"]])
    in_S, done = ctrl.getBoolean([c["in_S"], c["path_done"]])
    if done:
        break
    plant.setReal([p["omega"], p["v"]], [omega, v])      # Gauss-Seidel: no delay
    ctrl.doStep(t, h)
    plant.doStep(t, h)
    k += 1

print(f"path end reached at t = {t:.3f} s, y_tilde = {y_tilde:+.2e} m, in S: {bool(in_S)}")
for fmu in (ctrl, plant):
    fmu.terminate()
    fmu.freeInstance()
