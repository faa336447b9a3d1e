<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>mvbayes_ros</name>
  <version>0.1.0</version>
  <description>
    Live multi-camera, multi-person 3D human pose tracking by recursive Bayesian filtering
    (Kwon, Tanke and Gall, ACCV 2020): a tracker node, bag replay/record tools and benchmarks.
  </description>
  <maintainer email="maintainer@mvbayes-ros.example.org">mvbayes_ros maintainers</maintainer>
  <license>MIT</license>

  <!-- Runtime imports that have rosdep keys. -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <!-- /tf_static (ros/tf_static.py). Not on PyPI: without it the node runs and says it
       publishes no TF. -->
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>mvbayes_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!-- PyTorch (torch 2.13.0 CPU) is not a rosdep key on every platform; on an apt ROS
       install, install it with pip (see README). Kept here for platforms that map it. -->
  <exec_depend>python3-torch</exec_depend>
  <!-- pip-only keys (a package with them cannot be released on the ROS build farm):
       rosbags for bag conversion/replay/record (pip install rosbags==0.11.9) and onnxruntime
       for the 2D network of input_mode images and the part_fields node. onnx (the network's
       conversion at setup, vision/onnx_export.py) has no rosdep key: pip install onnx. -->
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-onnxruntime-pip</exec_depend>
  <!-- Launch files (launch/*.launch.py) and the RViz view (rviz/tracker.rviz). -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <test_depend>ament_copyright</test_depend>
  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>ament_xmllint</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>mvbayes_msgs</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
