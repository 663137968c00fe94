# MLflow's embedded default: a SQLite store in the repository, artifacts under ./mlruns.
# $MLFLOW_TRACKING_URI wins over this; for a team server use tracking=server.
uri: sqlite:///mlflow.db
