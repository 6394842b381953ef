# A Jetson Orin NX or Orin Nano robot (JetPack 5/6, mainline ina3221 hwmon driver) with the INA260 on the
# motor supply, as
#   `roslaunch pecc_ros1 ina_publisher.launch rails:=$(rospack find pecc_ros1)/config/rails_orin_nx_ina3221_ina260.yaml ina260_address:=0x45`
# publishes them (all in one pecc_ros1/RailPowers message a cycle on /ina_publisher/rails, which pecc_node
# meters, and each on a std_msgs/Float64 [W] topic of its own). The module's INA3221 (0x40) has VDD_IN,
# VDD_CPU_GPU_CV and VDD_SOC (NVIDIA Jetson Linux Developer Guide r35/r36, Platform Power and Performance,
# Jetson Orin NX and Orin Nano, "Power monitoring"): VDD_IN is the module's whole input and the two others are
# inside it, so the module is metered by VDD_IN alone; listing VDD_IN beside them is refused
# (pecc_ros1.hardware.rail_sets). MOTORS is outside the module. A profile for this robot must be swept with
# these two rails. See docs/rails.md for what each rail covers.
rails:
  - {name: VDD_IN, topic: /ina_publisher/rails, type: RailPowers}
  - {name: MOTORS, topic: /ina_publisher/rails, type: RailPowers}
