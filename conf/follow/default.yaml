# follow stage settings (see src/auvid/stages/follow.py)
{}
