# denoise stage settings (see src/auvid/stages/denoise.py)
{}
