# plan stage settings (see src/auvid/stages/plan.py)
{}
