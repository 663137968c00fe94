# train stage settings (see src/auvid/stages/train.py)
{}
