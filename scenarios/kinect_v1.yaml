# paper_table1 seen by Kinect v1 sensors (640 x 480, structured light, disparity quantisation).
include: paper_table1.yaml
name: kinect_v1
rig: {sensor: kinect_v1}
