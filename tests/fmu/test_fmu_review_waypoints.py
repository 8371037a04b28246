"""An FMU on an open waypoint path without a stop time reaches the path's end (CVODE steps
ahead of the communication point; the steppers never integrate past the last waypoint)."""

import pytest
from fmpy.fmi1 import FMICallException

import auvtrack as at

from fmu_helpers import Instance

FMI2_ERROR = 3
TEXT = "0,0;20,0;20,10"
PATH = at.WaypointPath([(0, 0), (20, 0), (20, 10)], 0.3)


@pytest.mark.parametrize("name", ["AUVClosedLoop", "AUVTracker"])
@pytest.mark.parametrize("controller", [0, 2], ids=["lookahead", "los"])
def test_an_fmu_without_stop_time_steps_to_the_end_of_an_open_path(fmus, name, controller):
    inst = Instance(fmus[name])
    inst.initialize(dict(path_type=3, waypoints=TEXT, path_speed=0.3, controller=controller))
    t = 0.0
    while t + 1.0 <= PATH.duration:
        inst.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=1.0)
        t += 1.0
    inst.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=PATH.duration - t)
    with pytest.raises(FMICallException) as e:
        inst.fmu.doStep(currentCommunicationPoint=PATH.duration, communicationStepSize=1.0)
    assert e.value.status == FMI2_ERROR
    assert "duration of the open WaypointPath" in inst.log.messages[-1][2]
    inst.free()
