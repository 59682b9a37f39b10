# docker compose -f docker/compose.yaml up --build
services:
  grasp-synth:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    ports:
      - "8080:8080"
    volumes:
      - grasp-data:/data
    restart: unless-stopped
volumes:
  grasp-data:
