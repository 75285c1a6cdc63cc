# soccer-vision: every parameter with its default (docs/vision.md). Use with
#   soccer-vision --ros-args --params-file soccer_vision.yaml
# or write your own with soccer-vision-calibrate.
soccer_vision:
  ros__parameters:
    team: 'blue'               # whose robots are home: 'blue' or 'yellow' (INTERFACES.md, Two teams)
    mode: 'chroma'             # 'chroma': Table 3.2 on the max-normalised pixel; 'thesis': raw RGB
    min_value: 45              # chroma: a pixel is classified only from this max channel up
    min_saturation: 0.45       # chroma: ... and from this saturation (max - min) / max up
    floor_check_below: 0.6     # chroma: ... below this only when nearer its colour than the floor's
    area_lo: 0.35              # a blob is like an object from this times its expected area ...
    area_hi: 2.8               # ... up to this times it
    min_blob_area: 2           # pixels: smaller blobs are noise
    window_m: 0.055            # metres: search window for a blue patch's front patches (3.3.2)
    lonely_m: 0.06             # metres: a yellow blob this near a blue patch is not an opponent
    opp_area_lo: 0.9           # a yellow blob is an opponent from this part of its patch area up
    companion_m: 0.05          # metres: ... and with no front-patch-like blob this near
    layout_tol_m: 0.014        # metres: largest error of the front patch layout of a robot
    ring_ratio: 0.45           # cover ring around a patch at most this bright relative to the patch
    connectivity: 8            # blob connectivity: 8 or 4
    subpixel: true             # sub-pixel centroids by colour unmixing (false: binary, as 3.2)
    mask_outside_field: true   # only the ball's colour counts beyond the field's lines
    refine_margin_px: 1.6      # pixels: extra blur margin of the refinement window
    red_rgb: [255, 0, 0]       # ball reference colour (Table 3.2)
    red_radius: 160.0          # ball colour radius in RGB distance (Table 3.2)
    red_paint: [230, 30, 25]   # ball colour as the camera sees it (unmixing)
    blue_rgb: [0, 0, 255]      # home centre patch reference colour (Table 3.2)
    blue_radius: 150.0         # its radius (Table 3.2)
    blue_paint: [25, 50, 230]  # its colour as the camera sees it
    yellow_rgb: [255, 255, 0]  # opponent patch / front patch reference colour (Table 3.2)
    yellow_radius: 170.0       # its radius (Table 3.2)
    yellow_paint: [240, 220, 20]  # its colour as the camera sees it
    magenta_rgb: [255, 0, 255]  # front patch reference colour (Table 3.2)
    magenta_radius: 160.0      # its radius (Table 3.2)
    magenta_paint: [225, 30, 210]  # its colour as the camera sees it
    cyan_rgb: [0, 255, 255]    # yellow team's bit-0 front patch reference colour (ours)
    cyan_radius: 120.0         # its radius (ours: keeps the floor out under a cast)
    cyan_paint: [20, 205, 225]  # its colour as the camera sees it
    cover_rgb: [15, 15, 15]    # the robots' black cover, what patch edges blend with
    floor_rgb: [40, 70, 45]    # the floor as the camera sees it (chroma: dull pixels near it are floor)
