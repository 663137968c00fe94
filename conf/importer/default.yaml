# import stage (`auvid import`, src/auvid/stages/import_logs.py): your own CSV/Parquet test logs
# -> the dataset format of src/auvid/data/schema.py. Every log is checked before anything is written.
input_dir: data/logs        # folder with one log per test (*.csv, *.parquet)
output_dir: data/imported   # dataset folder written (manifest.json + <test>.parquet)
pattern: "*"                # file-name glob inside input_dir
vehicle: imported           # vehicle name recorded in the manifest
# schema column -> column name in your logs (columns not listed are looked up by their schema name:
# t u v w p q r x y z phi theta psi delta1 delta2 n). Velocity columns may be absent: the DOFs present
# are recorded in the manifest (`dofs`) and later stages model only those.
columns: {}
# schema column -> unit of your log column. Allowed: time s|ms|min; u v w m/s|kn|km/h|cm/s|ft/s;
# p q r rad/s|deg/s; x y z m|cm|mm|ft; phi theta psi delta1 delta2 rad|deg; n rps|rpm|rad/s|hz.
# Columns not listed are taken as SI (s, m/s, rad/s, m, rad, rps).
units: {}
# constant for an absent position/attitude/fin column (e.g. a surface ship: {z: 0, theta: 0, delta2: 0})
fill: {}
sample_rate_hz: null        # null: keep each log's rate; a number: resample every log to it
irregular: resample         # irregular sampling: resample (linear, with a warning) | refuse (error)
irregular_tolerance: 0.05   # a step whose dt differs from the median by more than this counts
min_rows: 100               # shortest usable test (longer than the model window + horizon)
default_split: train        # split of a log whose name has no 'val'/'validation' in it
# per-file settings by file stem: kind (hzz|vzz|turning|custom), split, rudder_deg, check_deg
# (kind is otherwise read from the name: hzz / vzz / turn; anything else is custom)
tests: {}
figures: true               # one figure per imported test under <paths.figures>/import/
