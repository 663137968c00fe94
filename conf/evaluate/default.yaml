# evaluate stage settings (see src/auvid/stages/evaluate.py)
{}
