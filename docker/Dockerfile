# grasp-synth: build in the Rust image, run as a non-root user on a slim Debian.
FROM rust:1.95-bookworm AS build
WORKDIR /src
COPY Cargo.toml Cargo.lock ./
COPY src ./src
COPY migrations ./migrations
COPY benches ./benches
COPY examples ./examples
RUN cargo build --release --locked --bin grasp-synth

FROM debian:bookworm-slim
RUN apt-get update \
 && apt-get install -y --no-install-recommends ca-certificates curl \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --uid 10001 --home-dir /data --create-home grasp
COPY --from=build /src/target/release/grasp-synth /usr/local/bin/grasp-synth
USER grasp
WORKDIR /data
VOLUME ["/data"]
ENV GRASP_SYNTH_BIND=0.0.0.0:8080 \
    GRASP_SYNTH_DATABASE=/data/grasp-synth.db \
    GRASP_SYNTH_LOG_FORMAT=json
EXPOSE 8080
HEALTHCHECK --interval=15s --timeout=3s --start-period=10s --retries=3 \
  CMD curl -fsS http://127.0.0.1:8080/healthz || exit 1
ENTRYPOINT ["grasp-synth"]
CMD ["serve"]
