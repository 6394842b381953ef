# The simulated AGR's power rails as the recorded bags (test/bags) hold them: one std_msgs/Float64 [W] topic
# per rail, the name lowercased (they were recorded before /ina_publisher/rails, config/sim_rails.yaml's).
# The Xavier's two INA3221 (GPU, CPU, SOC; CV, VDDRQ, SYS5V: the lidar and the camera) and the INA260 on
# the motor supply (MOTORS). /ina_publisher/total is their sum: not a rail of its own, so not listed.
rails:
  - {name: GPU, topic: /ina_publisher/gpu, type: Float64}
  - {name: CPU, topic: /ina_publisher/cpu, type: Float64}
  - {name: SOC, topic: /ina_publisher/soc, type: Float64}
  - {name: CV, topic: /ina_publisher/cv, type: Float64}
  - {name: VDDRQ, topic: /ina_publisher/vddrq, type: Float64}
  - {name: SYS5V, topic: /ina_publisher/sys5v, type: Float64}
  - {name: MOTORS, topic: /ina_publisher/motors, type: Float64}
