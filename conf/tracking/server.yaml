# A shared MLflow tracking server (for example one backed by PostgreSQL, see docs/scaling-out.md).
uri: http://127.0.0.1:5000
