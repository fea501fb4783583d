"""Baselines that feedback-ik is measured against, on the same robots, paths and dt.

* :mod:`.clik`: Pinocchio's classic closed-loop IK (damped least squares, log6 or position
  error, explicit Euler), written out plainly as its examples do.
* :mod:`.pink_peer`: pink, the QP-based differential IK on Pinocchio (optional extra
  ``pink``: ``pin-pink`` with the ``daqp`` solver).
* :mod:`.neural`: the paper's neural-network baseline, an MLP trained offline on forward
  kinematics samples and evaluated open loop (optional extra ``nn``: scikit-learn).

Each returns a :class:`~feedback_ik.results.TrackingResult`, so every method is scored by
the same code (:func:`result_from_configurations`).
"""

from .common import result_from_configurations

__all__ = ["result_from_configurations"]
