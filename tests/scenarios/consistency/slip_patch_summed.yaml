# The slip patch with the gyro's innovations also summed over 1 s at the slip gate (slip_window):
# a slip that builds up over several readings, each inside its own gate, is found too.
extends: slip_patch.yaml
name: slip_patch_summed
robot:
  estimator: {slip_window: 1.0}
