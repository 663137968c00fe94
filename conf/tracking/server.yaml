# A shared MLflow tracking server (for example one backed by PostgreSQL, see README).
uri: http://127.0.0.1:5000
