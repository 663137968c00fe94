# REMUS 100 (filled by the vehicle module)
name: remus100
