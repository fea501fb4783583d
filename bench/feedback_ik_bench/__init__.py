"""feedback-ik-bench: feedback-ik measured against its peers and baselines.

* :mod:`.tables`: each benchmark table, timed around the public call, beside a peer or a
  baseline measured in the same run;
* :mod:`.baselines`: the peers and baselines themselves (CLIK, pink, placo, the paper's NN,
  TRAC-IK, the Robotics Toolbox, EAIK, ikpy);
* :mod:`.cli`: the ``feedback-ik-bench`` command.

The core package (``feedback_ik``) never imports this one.
"""
