# The skyrelay binary and the bundled scenarios in a small image, for the Kubernetes
# Indexed Job (sweep-job.yaml) or a Slurm site's container runtime:
#   docker build -f docs/cluster/Dockerfile -t skyrelay:0.1 .
# (from the repository root; the first build compiles the Rerun SDK and takes a while)
FROM rust:1.95-bookworm AS build
WORKDIR /src
COPY . .
RUN cargo build --release --locked --bin skyrelay

FROM debian:bookworm-slim
COPY --from=build /src/target/release/skyrelay /usr/local/bin/skyrelay
COPY --from=build /src/scenarios /scenarios
WORKDIR /work
ENTRYPOINT ["skyrelay"]
