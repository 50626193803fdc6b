# Single lives as a Kubernetes Indexed Job: `completions` shards of the
# protocol, `parallelism` pods at a time (the knob), pod i runs shard i of
# completions (JOB_COMPLETION_INDEX; MTQ_SHARDS must equal completions), rows
# to the run folder on a shared volume (ReadWriteMany). A pod that fails is
# retried (backoffLimit) with the same index and resumes its shard: the lives
# already in the rows are skipped. The run config is the hard-life
# benchmark's; the lives are the shipped prior's hard lives, goal visible.
#   kubectl apply -f deploy/k8s/lives-job.yaml
#   kubectl get job mtq-lives -w
#   (later, from any pod with the volume) launch/mtq report /var/lib/mtqwale/run
apiVersion: v1
kind: ConfigMap
metadata:
  name: mtq-lives-config
  labels: {app.kubernetes.io/part-of: mtqwale, app.kubernetes.io/component: lives}
data:
  run.pbtxt: |
    run_id: "hard-lives"
    seed: 1
    env { novelty_radius: 0.3 }
    sac { embedding: SINE batch_size: 256 hidden: 256 layers: 2 num_tasks: 7 }
    discriminator {
      hidden: 128 layers: 1 lr: 3e-4 batch_size: 256 off_task_weight: 0.5 mixup: true
      min_online: 512
    }
    single_life {
      trials_per_task: 200 max_steps: 100000 learning_starts: 1000 add_env_reward: true
      biased_update_interval: 100 prior_transitions: 50000 lockstep_k: 1
      methods: MT_QWALE methods: MT_SAC_FINETUNE methods: MT_SAC_FROZEN
      prior_dir: "deploy/prior" trajectory_stride: 1000
    }
---
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: mtq-lives-run
  labels: {app.kubernetes.io/part-of: mtqwale, app.kubernetes.io/component: lives}
spec:
  accessModes: [ReadWriteMany]   # every shard's pod writes its own rows file here
  resources: {requests: {storage: 2Gi}}
---
apiVersion: batch/v1
kind: Job
metadata:
  name: mtq-lives
  labels: {app.kubernetes.io/part-of: mtqwale, app.kubernetes.io/component: lives}
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 4
  backoffLimit: 16
  template:
    metadata:
      labels: {app.kubernetes.io/part-of: mtqwale, app.kubernetes.io/component: lives}
    spec:
      restartPolicy: OnFailure
      containers:
        - name: lives
          image: mtqwale:latest
          args: ["lives", "--lives", "/opt/mtqwale/deploy/prior/hard_lives.jsonl",
                 "--masking", "off"]
          env:
            - {name: MTQ_SHARDS, value: "8"}
            - {name: OPENBLAS_NUM_THREADS, value: "1"}
          resources: {requests: {cpu: "1", memory: 1Gi}, limits: {memory: 2Gi}}
          volumeMounts:
            - {name: config, mountPath: /etc/mtqwale}
            - {name: run, mountPath: /var/lib/mtqwale/run}
      volumes:
        - {name: config, configMap: {name: mtq-lives-config}}
        - {name: run, persistentVolumeClaim: {claimName: mtq-lives-run}}
