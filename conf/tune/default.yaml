# tune stage settings (see src/auvid/stages/tune.py)
{}
