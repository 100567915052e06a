"""A walker as plain data: what to build, on any process (a Dask worker included).

``WalkerSpec`` names the controller's robot, the plant's robot (a plant that is not the model),
the closed loop's and MuJoCo's settings, the engine, the samples recorded and the event-based
law. It pickles small, and ``build`` makes its walker once per process: specs that compare equal
share one walker (it is reset before every walk), so sweep tasks that carry the same spec pay for
the models and compiled functions once. ``mujoco`` is imported only when a MuJoCo walker is built
(a documented optional heavy import). A walker on a plant that is not the model (a robustness
trial's) is built anew each time: each trial draws its own plant.
"""

from __future__ import annotations

import dataclasses
import hashlib
import pickle
from dataclasses import dataclass, field

from ..artifacts import content_hash
from ..control.event_feedback import EventFeedback
from ..control.law import HZDLaw
from ..control.reaction import Reaction, RecoveryConfig
from ..errors import ConfigError
from ..model.params import RobotParams
from ..model.robot import BipedModel
from ..schema import check_choice
from ..sweep import memo
from .model_walker import BACKENDS, ModelWalker
from .settings import ExecConfig, MujocoConfig
from .walker import Walker

ENGINES = ("model", "mujoco")


def controller_model(params: RobotParams) -> BipedModel:
    """The BipedModel of ``params``, built once per process.

    Args:
        params: the robot.
    Returns:
        BipedModel.
    """
    return memo(("model", content_hash(params.to_dict())), lambda: BipedModel(params))


@dataclass(frozen=True)
class WalkerSpec:
    """What a walker is made of.

    controller: the robot the controller believes in. loop: the closed loop (``[execute]``).
    plant: the robot simulated (None: the controller's). engine: "model" (``ModelWalker``) or
    "mujoco" (``MujocoWalker``). samples: samples recorded per phase on the model (None:
    ``loop.samples_per_phase``; 0: the integrator's steps). feedback: the event-based stride law
    (``control.event_feedback``), or None. mujoco: the MuJoCo loop (``[mujoco]``). backend: the
    model walker's "compiled" loop or the "pinocchio" reference. recovery: the law's reaction to a
    measured push (``[recovery]``, ``control.reaction``).
    """

    controller: RobotParams
    loop: ExecConfig = field(default_factory=ExecConfig)
    plant: RobotParams | None = None
    engine: str = "model"
    samples: int | None = None
    feedback: EventFeedback | None = None
    mujoco: MujocoConfig = field(default_factory=MujocoConfig)
    backend: str = "compiled"
    recovery: RecoveryConfig = field(default_factory=RecoveryConfig)

    def __post_init__(self):
        check_choice("engine", self.engine, ENGINES)
        check_choice("backend", self.backend, BACKENDS)
        if self.recovery.enabled and self.recovery.step_back:
            if self.recovery.step_back_mu > self.loop.friction:
                raise ConfigError(f"recovery.step_back_mu = {self.recovery.step_back_mu} exceeds the ground's "
                                  f"execute.friction = {self.loop.friction}: a plan cannot count on friction the "
                                  "ground does not give", "recovery.step_back_mu", self.recovery.step_back_mu)

    def with_plant(self, plant: RobotParams | None) -> "WalkerSpec":
        """The same walker on another plant (None: the controller's robot)."""
        return dataclasses.replace(self, plant=None if plant == self.controller else plant)

    def build(self) -> Walker:
        """The walker: made once per process for equal specs on the controller's robot, anew for a
        plant that is not it.

        Returns:
            ModelWalker or MujocoWalker.
        """
        if self.plant is not None:
            return self._make()
        return memo(("walker", hashlib.sha256(pickle.dumps(self)).hexdigest()), self._make)

    def _make(self) -> Walker:
        nominal = controller_model(self.controller)
        reaction = Reaction.of(self.recovery, self.loop.min_touchdown_progress) if self.recovery.enabled else None
        law = HZDLaw(nominal, self.loop.kp, self.loop.kd, self.feedback, reaction)
        plant = self.plant or self.controller
        if self.engine == "mujoco":
            from .mujoco_walker import MujocoWalker  # optional heavy import: mujoco
            return MujocoWalker(plant, law, self.loop, self.mujoco)
        model = nominal if plant == self.controller else BipedModel(plant)
        n = self.loop.samples_per_phase if self.samples is None else self.samples
        c = self.loop
        return ModelWalker(model, law, c.friction, c.rtol, c.atol, n, self.backend, c.min_touchdown_progress,
                           c.max_cop_m, c.max_torque_nm)
