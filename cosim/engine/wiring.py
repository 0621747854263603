"""The five connections of the closed loop: the one definition of which output feeds which input
(docs/design.md, "Master: connections and initialisation").

The plant's pose as its sensor reads it is the controller's measurement (x_meas, y_meas,
theta_meas: the pose itself unless the plant's sensor delay or noise is set), the controller's
commands are the plant's inputs::

    plant.x_meas, plant.y_meas, plant.theta_meas  ->  controller.x, controller.y, controller.theta
    controller.omega, controller.v_cmd  ->  plant.omega, plant.v

The master (:mod:`cosim.engine.master`, and through it the native stepper, which receives the
connections as value references and columns), the importers (:mod:`cosim.importers.libcosim`,
:mod:`cosim.importers.ecos`), the exported system (:mod:`cosim.importers.export.system`) and
the stepping benchmark all read them from here.
"""

from __future__ import annotations

__all__ = ["CONTROLLER", "PLANT", "PLANT_TO_CONTROLLER", "CONTROLLER_TO_PLANT", "CONNECTIONS"]

#: role names of the two FMUs, as the recorded signals are keyed ("plant.x", "controller.omega")
CONTROLLER = "controller"
PLANT = "plant"

#: (plant output, controller input) pairs
PLANT_TO_CONTROLLER = (("x_meas", "x"), ("y_meas", "y"), ("theta_meas", "theta"))
#: (controller output, plant input) pairs
CONTROLLER_TO_PLANT = (("omega", "omega"), ("v_cmd", "v"))

#: every connection as ((from role, output), (to role, input)), the plant's outputs first
CONNECTIONS = (tuple(((PLANT, src), (CONTROLLER, dst)) for src, dst in PLANT_TO_CONTROLLER)
               + tuple(((CONTROLLER, src), (PLANT, dst)) for src, dst in CONTROLLER_TO_PLANT))
