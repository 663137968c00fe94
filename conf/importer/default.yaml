# importer stage settings (see src/auvid/stages/importer.py)
{}
