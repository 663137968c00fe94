# denoise stage settings (see src/auvid/stages/denoise.py, Mei et al. 2024 Section 2)
channels: [u, v, w]            # columns to denoise; any schema column except t and the rudders
bases: [haar, db3, bior2.4, coif3, sym2, dmey, rbio2.4]  # the paper's Table 1 bases
levels: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]  # capped per test at pywt.dwt_max_level (reported)
mode: symmetric                # PyWavelets boundary mode
threshold: improved            # hard (Eq. 2) | soft (Eq. 3) | improved (Eq. 4)
alpha: 2.0                     # Eq. 4 adjustment parameters (paper: 2 and 0.5)
gamma: 0.5
level_dependent: false         # true: sigma and lambda per level instead of the universal one
selection: sure                # sure | gcv (truth-free rules) | fixed (use denoise.fixed)
fixed: {basis: dmey, level: 10}  # the paper's choice: used when selection=fixed, and where
                               # the threshold functions are compared as in the paper
probes: 2                      # Monte Carlo probes for the denoiser's divergence (SURE/GCV)
split: train                   # tests the sweep and the selection use (null: all); all are denoised
compare_thresholds: [hard, soft, improved]  # compared at each channel's pick and at fixed
paper_test: hzz_20_20          # test the paper compares them on (Fig. 1b; null: pooled only)
figure_test: null              # test shown in the figures (null: the first hzz test of the split)
figure_channel: u
figures: true                  # false: skip the figures (tables, metrics, dataset only)
