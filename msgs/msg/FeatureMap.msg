# Dense features of a frozen vision foundation model for one camera image.
# Published by radio_features; read by salon_costmap and affordance_head.

uint8 ENCODING_FLOAT32=0  # values are in `data`
uint8 ENCODING_FLOAT16=1  # values are IEEE 754 binary16 bit patterns in `data_f16` (half the bandwidth)

std_msgs/Header header               # stamp of the source image; frame_id is the camera optical frame
string model_id                      # which model produced the features, e.g. "dinov2_vits14"
uint32 channels                      # C
uint32 height                        # h, feature cells
uint32 width                         # w, feature cells
uint32 stride                        # input pixels per feature cell (the patch size)
sensor_msgs/CameraInfo camera_info   # the image as the model saw it, after resize and crop
uint8 encoding                       # one of ENCODING_*
float32[] data                       # C*h*w values, CHW row-major, when encoding is ENCODING_FLOAT32
uint16[] data_f16                    # C*h*w values, CHW row-major, when encoding is ENCODING_FLOAT16
