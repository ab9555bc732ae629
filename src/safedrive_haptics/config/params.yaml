/**:                             # every node name and namespace (-r __ns:=, -r __node:=)
  ros__parameters:
    port: out/haptics.pty          # the emulator's --link path in the demo; a real device: /dev/ttyACM0
    baud: 115200
    heartbeat_hz: 10.0
    hold_ms: 500                   # device stops on its own 500 ms after the last frame
    watchdog_timeout_s: 0.3
    min_on_time_s: [0.5, 0.5, 0.5] # levels 1, 2, 3
    ack_timeout_s: 0.2
    reconnect_max_s: 2.0
    diagnostics_period_s: 1.0
    eba_rate_hz: 10.0              # brake request state republished; offered deadline 0.3 s
