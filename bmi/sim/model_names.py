"""Name lookups that both simulator backends share: sensor columns and body ids."""

from __future__ import annotations

import mujoco

from bmi.errors import BmiError


class ModelNames:
    """Sensors and bodies of one model by name; unknown names are a ``BmiError``."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self._model = model
        self._sensors = {
            model.sensor(i).name: slice(int(model.sensor_adr[i]),
                                        int(model.sensor_adr[i] + model.sensor_dim[i]))
            for i in range(model.nsensor)}

    def sensor(self, name: str) -> slice:
        """Columns of sensor ``name`` in ``sensordata``."""
        try:
            return self._sensors[name]
        except KeyError:
            raise BmiError(f"the model has no sensor {name!r}") from None

    def body(self, name: str) -> int:
        """Id of body ``name``."""
        body_id = mujoco.mj_name2id(self._model, mujoco.mjtObj.mjOBJ_BODY, name)
        if body_id < 0:
            raise BmiError(f"the model has no body {name!r}")
        return body_id
