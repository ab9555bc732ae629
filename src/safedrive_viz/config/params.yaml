# safedrive_viz: image overlays, 3D markers and the camera TF (no effect on the safety chain).
/**:
  ros__parameters:
    vehicle_frame: base_link            # frame of tracks and ranged objects (REP 103)
    camera_frame: camera_optical_frame  # image frame, used when the detections carry none
    publish_camera_tf: true             # base_link -> camera_frame on /tf_static
    camera_height_m: 1.65               # camera above the road [m] (ranging: the same)
    camera_to_bumper_m: 1.65            # camera behind the front bumper [m] (ranging too)
    label_height_px: 12.0               # height of the labels on the image [px]
    max_pending_frames: 30              # frames kept while waiting for their danger
    max_rate_hz: 15.0                   # display rate: most frames drawn per second (steady
                                        # clock; a change of status always); 0: every frame
