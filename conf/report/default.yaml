# report stage settings
out_dir: reports
