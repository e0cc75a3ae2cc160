# An example Ray cluster for the `paper` variants (`ray up configs/ray-cluster.yaml`), here on AWS;
# adapt provider, region and instance types to your cloud. Every node installs arcs with the
# extras the games need; the MuJoCo games also need the zoo victim files on every node, at the
# same path (ARCS_ZOO_DIR). The experiment folder (--out) must be on a file system all nodes
# mount (EFS here), since every cell writes its run folder there.
#
#   ray up configs/ray-cluster.yaml
#   ray attach configs/ray-cluster.yaml
#   arcs experiment run table1 --variant paper --out /shared/table1 --executor ray --address auto
#   arcs report /shared/table1
cluster_name: arcs
max_workers: 8
provider:
  type: aws
  region: us-east-1
available_node_types:
  head:
    node_config: {InstanceType: c6i.4xlarge}
    resources: {}
  worker:
    node_config: {InstanceType: c6i.8xlarge}
    min_workers: 0
    max_workers: 8
    resources: {}
head_node_type: head
file_mounts:
  /opt/zoo: ./zoo            # the agent-zoo victim files (not shipped with arcs)
setup_commands:
  - sudo mkdir -p /shared && sudo mount -t efs fs-XXXXXXXX:/ /shared || true
  - pip install 'torch==2.13.0' 'arcs[mujoco,highway,llm,ray] @ git+https://example.invalid/arcs.git'
  - echo 'export ARCS_ZOO_DIR=/opt/zoo' >> ~/.bashrc
