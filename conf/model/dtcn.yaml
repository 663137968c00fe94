# DTCN architecture (Mei et al. 2024, Table 2) and its four hyperparameters (Table 5 tunes them);
# training budgets (epochs, batch) are in conf/train, Adam is the optimiser (Table 2).
# Inputs of every DOF's model, per time step of the window. Table 2 says 9 dimensions, the text
# names 6 states + 2 rudders; we add roll and pitch angles, on which the restoring forces g(eta)
# depend (10 inputs). `experiments/dtcn_samples.py inputs` measures the effect of dropping them.
# auto: from the DOFs the dataset's manifest lists (auvid.data.schema.auto_inputs): the DOFs, phi
# with roll, theta with pitch, delta1 with sway/yaw, delta2 with heave/pitch; for the 6-DOF AUV
# exactly [u, v, w, p, q, r, phi, theta, delta1, delta2], for a u, v, p, r ship
# [u, v, p, r, phi, delta1]. Or a list of state and rudder columns.
inputs: auto
# increment: learn nu_{k+1} - nu_k (default; see `experiments/dtcn_samples.py target`); next: nu_{k+1}
target: increment
# Half-width h of the central difference that estimates the increment target (h = 1: the plain
# nu_{k+1} - nu_k; larger h averages the sensor noise out of the target, see features.py).
target_smoothing: 5
# Window length in samples (25 Hz); chosen by `experiments/dtcn_samples.py window`.
window: 10
kernel_size: 5
filters: 64
conv_layers: 2   # 1D convolution layers per residual block
blocks: 2        # residual blocks n = 1, 2 with dilation 2^(n-1)
dropout: 0.1
# Untuned defaults (Parameters 1-4), inside the paper's search box
lr: 1.0e-3
weight_decay: 1.0e-4
neurons: 32
keys: 16
