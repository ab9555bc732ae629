/**:
  ros__parameters:
    model_path: ''                 # '' = bundled YOLOv4-tiny (COCO), converted into .cache/models/
    names_path: ''                 # '' = the bundled coco.names
    class_map_path: ''             # '' = 1:1 for KITTI-labelled models, else coco_to_kitti.yaml
    input_width: 640               # KITTI 1242x375 letterboxed into 640x192 (multiples of 32)
    input_height: 192
    score_threshold: 0.25
    nms_threshold: 0.45
    cross_class_nms_threshold: 0.7
    threads: 1                     # onnxruntime intra-op threads (1: CPU for the rest of the graph)
    use_cuda: true
    precision: int8                # bundled model: int8 (quantized into .cache/models) or fp32
    band_height_px: 64             # horizon band pass at native resolution [rows]; 0 = off
    band_centre_fraction: 0.48     # its centre row / image height (KITTI: cy 173-181 of 375)
    band_width_px: 640             # its width [columns]; 0 = the whole width
    band_centre_x_fraction: 0.5    # its centre column / image width
    publish_debug_image: false
