# Manoeuvres of Table 4 + validation set (filled by the vehicle module)
tests: []
