# DTCN architecture (Table 2) and hyperparameters
name: dtcn
