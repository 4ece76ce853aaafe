"""``wear-reducer replay RUN --export-sensors FILE.csv``: a recording's reducer/sensors as the
CSV ``wear-reducer estimate-wear --signals`` reads (sim_core.monitoring.observer.CSV_COLUMNS), so the
observer runs offline on what a twin (or a car's logger, converted) recorded."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from wear_reducer.recording.read import ReplayError, read_recording

__all__ = ["export_sensors"]


def export_sensors(recording: str | Path, csv_path: str | Path) -> int:
    """Write the recording's SensorSamples (every message of a topic ending in /reducer/sensors,
    in time order) to ``csv_path``; returns the number of samples. ReplayError when the
    recording has none (sim_node publishes them with sensor_rate_hz > 0)."""
    from mcap_ros2.decoder import DecoderFactory

    from sim_core.monitoring.observer import samples_to_csv
    from sim_core.monitoring.sensors import SENSOR_COLUMNS, SensorSamples
    from wear_reducer.messages.sensors import SENSOR_FIELDS  # (message field, SensorSamples field)

    rec = read_recording(recording)
    topics = [t for t in rec.channels if t.rstrip("/").endswith("reducer/sensors")]
    if not topics:
        raise ReplayError(f"{recording}: no reducer/sensors in the recording (sim_node publishes them with "
                          "sensor_rate_hz > 0, e.g. --scenario reversal-test)")
    fac = DecoderFactory()
    decoders: dict[int, object] = {}
    cols: dict[str, list[np.ndarray]] = {k: [] for k in SENSOR_COLUMNS}  # the CSV's (not the housing)
    for _ch, schema, m in rec.iter_raw(topics):
        if schema is None:
            continue
        dec = decoders.get(schema.id)
        if dec is None:
            dec = decoders[schema.id] = fac.decoder_for("cdr", schema)
        msg = dec(m.data)  # type: ignore[operator]
        for f, k in SENSOR_FIELDS:
            cols[k].append(np.asarray(getattr(msg, f), dtype=float))
    arr = {k: np.concatenate(v) if v else np.zeros(0) for k, v in cols.items()}
    order = np.argsort(arr["time_s"], kind="stable")
    keep = order[np.concatenate([[True], np.diff(arr["time_s"][order]) > 0])] if order.size else order
    samples = SensorSamples(**{k: v[keep] for k, v in arr.items()})
    samples_to_csv(samples, str(csv_path))
    return len(samples)
