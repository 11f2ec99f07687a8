"""Federated HANet on Flower 1.23's Message API (seed 001 Sec. III-A: FedAvg over three sites).

- `client_app.app` / `server_app.app`: the ClientApp and ServerApp; `app/pyproject.toml` is the
  Flower app config that `flwr run` reads (components, run-config defaults, federations).
- `simulate.run_simulation`: `flwr run` on the local simulation federation (Ray back end).
- `deploy.run_deployment`: a real SuperLink and three SuperNodes on 127.0.0.1 (TLS, node auth).
- `certs.make_certs`: the private CA, server certificate and SuperNode keys for the deployment.
"""
