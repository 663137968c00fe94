# report stage settings (see src/auvid/stages/report.py)
{}
