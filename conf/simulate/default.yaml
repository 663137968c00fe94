# simulate stage settings (see src/auvid/stages/simulate.py)
{}
