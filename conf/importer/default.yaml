# import stage (`auvid import`, src/auvid/stages/import_logs.py): your own test logs (CSV, Parquet,
# whitespace/tab text) -> the dataset format of src/auvid/data/schema.py. Every log is checked
# before anything is written. Every key of `columns`, `units` and `fill` is listed, so each one can
# be set on the command line, e.g. `auvid import importer.columns.u=surge importer.units.u=kn`.
input_dir: data/logs        # folder with one log per test (*.csv, *.tsv, *.txt, *.dat, *.parquet)
output_dir: data/imported   # dataset folder written (manifest.json + <test>.parquet)
pattern: "*"                # file-name glob inside input_dir
vehicle: imported           # vehicle name recorded in the manifest
# Schema column -> column name in your logs; null: the column is looked up by its schema name.
# Velocity DOFs (u v w p q r) may be absent: the DOFs present are recorded in the manifest (`dofs`)
# and later stages model only those. Instead of body u, v you may map earth-frame velocities over
# ground (vn, ve and optionally vd, NED) or speed and course over ground (sog, cog): they are
# rotated to the body frame with the logged attitude (heading psi, and phi/theta when logged);
# sources are used only when mapped here, never by a matching column name alone.
columns: {t: null, u: null, v: null, w: null, p: null, q: null, r: null, x: null, y: null,
          z: null, phi: null, theta: null, psi: null, delta1: null, delta2: null, n: null,
          vn: null, ve: null, vd: null, sog: null, cog: null}
# Unit of each log column; null: SI (s, m/s, rad/s, m, rad, rps). Allowed (case-insensitive, common
# spellings such as knots, kts, dps, degrees also work; a leading '-' flips the sign):
#   t: s ms us min h; u v w vn ve vd sog: m/s kn km/h cm/s mm/s ft/s mph;
#   p q r: rad/s deg/s deg/min rad/min deg/h; x y z: m cm mm km ft nmi;
#   phi theta psi delta1 delta2 cog: rad deg; n: rps rpm rad/s hz.
units: {t: null, u: null, v: null, w: null, p: null, q: null, r: null, x: null, y: null,
        z: null, phi: null, theta: null, psi: null, delta1: null, delta2: null, n: null,
        vn: null, ve: null, vd: null, sog: null, cog: null}
# Constant for an absent position/attitude/fin column, null: required (a surface ship: z 0,
# theta 0, delta2 0). Velocities are never filled.
fill: {x: null, y: null, z: null, phi: null, theta: null, psi: null, delta1: null, delta2: null}
# How text logs are read. sep null: ',' for .csv, tab for .tsv, any whitespace for .txt/.dat;
# skip_rows: lines before the header line (or before the data when `names` is given); names: the
# column names of a log without a header line (null: the first line after skip_rows is the header).
text: {sep: null, skip_rows: 0, names: null}
# Sampling step (s) when the logged time stamps are rounded (e.g. to 3 significant digits, which
# makes them repeat) or absent: t = row x step, checked against the logged stamps within one step
# plus half their rounding quantum. null: use the logged time column.
time_step_s: null
sample_rate_hz: null        # null: keep each log's rate; a number: resample every log to it
irregular: resample         # irregular sampling: resample (linear, with a warning) | refuse (error)
irregular_tolerance: 0.05   # a step whose dt differs from the median by more than this counts
# A text log whose last row is cut off (the file ended mid-row: fewer fields than the rows before
# it, or a last value shorter than theirs and no number or a step far outside the column's):
truncated_last_row: drop    # drop: drop that row, with a note | error: refuse the log
min_rows: 100               # shortest usable test (longer than the model window + horizon)
default_split: train        # split of a log whose name has no 'val'/'validation' in it
# Unit checks from the signals themselves: each angle against the integral of its rates, the
# heading against the course over ground of the x, y track, the speed against the track length.
# A factor beyond max_ratio (speed: max_speed_ratio, which leaves room for currents) is an error
# naming the column and the unit that fits. The measured factors go to the manifest.
consistency:
  enabled: true
  min_correlation: 0.8        # judge a pair only when its signals correlate at least this much
  max_ratio: 3.0              # deg vs rad is a factor 57, deg/min vs deg/s 60
  max_speed_ratio: 1.5        # kn vs m/s is a factor 1.94
  min_course_change_deg: 10   # the track must turn this much before the heading is judged
  min_angle_change_deg: 2     # an angle (or its rates' integral) must span this much to be judged
# Per-file settings by file stem: kind (hzz|vzz|turning|custom), split, rudder_deg (signed: the
# first rudder of a zigzag, the rudder of a turn), check_deg (kind is otherwise read from the name:
# hzz / vzz / turn; anything else is custom). On the command line: +importer.tests.<stem>.split=...
tests: {}
figures: true               # one figure per imported test under <paths.figures>/import/
