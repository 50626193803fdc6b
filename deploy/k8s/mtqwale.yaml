# mtqwale on Kubernetes: one image (deploy/container), discovery through a
# Fast DDS discovery server (pod networks carry no multicast), the replay
# server and the learner as StatefulSets with their run folders on volumes,
# the actors as a StatefulSet whose replica count is the scaling knob.
#   kubectl apply -f deploy/k8s/mtqwale.yaml
#   kubectl scale statefulset mtq-actor --replicas=8
# Every pod runs as the image's user on a read-only root file system, with no
# capabilities and the runtime's default seccomp profile; a NetworkPolicy
# admits only the run's own pods to each other.
# deploy/k8s/README.md: why each kind, probes, watching, killing the learner.
apiVersion: v1
kind: ConfigMap
metadata:
  name: mtq-config
  labels: {app.kubernetes.io/part-of: mtqwale}
data:
  run.pbtxt: |
    # The demo's pretraining (deploy/configs/demo.pbtxt) as a Kubernetes cluster:
    # actors' ids come from their pods' ordinals, their tasks from env.tasks.
    run_id: "k8s"
    seed: 1
    dds {
      domain_id: 42
      participant_profile: "mtq_participant_udp"  # pods share no /dev/shm
      # Open to every pod of the cluster network: SERVER discovery does not
      # combine with dds.security in Fast DDS 2.9 (docs/security.md).
      insecure_network: true
      discovery { mode: SERVER servers: "mtq-discovery:11811" }
    }
    cluster {
      process { role: "discovery" id: 0 }
      process { role: "replay" id: 0 }
      process { role: "learner" id: 0 }
      process { role: "discriminator" id: 0 }
    }
    env { layout: METAWORLD }
    sac { embedding: SINE batch_size: 256 hidden: 256 layers: 2 init_alpha: 0.05 bc_weight: 1.0 }
    replay {
      capacity_per_task: 100000
      min_size_to_sample: 2000
      samples_per_insert: 128
      error_buffer: 512000
      demo_episodes_per_task: 40
      prior_dataset: "deploy/prior/prior.mtqd"
    }
    actor { transitions_per_message: 50 expert_episodes: 0 eval_every_episodes: 4 }
    learner {
      publish_every_updates: 100
      checkpoint_every_updates: 2000
      checkpoint_every_seconds: 60
      prefetch_batches: 4
      demo_share: 0.5
      bc_warmstart_updates: 25000
    }
    discriminator { max_updates_per_s: 50 prior_checkpoint: "deploy/prior/checkpoint.bin" }
---
# The discovery server: a Deployment (stateless: its clients register again
# after a restart, within its 3 s lease) behind a Service with a stable name.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: mtq-discovery
  labels: {app.kubernetes.io/part-of: mtqwale, app.kubernetes.io/component: discovery}
spec:
  replicas: 1
  selector: {matchLabels: {app.kubernetes.io/component: discovery}}
  template:
    metadata:
      labels: {app.kubernetes.io/part-of: mtqwale, app.kubernetes.io/component: discovery}
    spec:
      securityContext: {runAsNonRoot: true, runAsUser: 10001, runAsGroup: 10001, seccompProfile: {type: RuntimeDefault}}
      containers:
        - name: discovery
          image: mtqwale:latest
          securityContext: {allowPrivilegeEscalation: false, readOnlyRootFilesystem: true, capabilities: {drop: [ALL]}}
          args: ["discovery"]
          env: [{name: MTQ_ID, value: "0"}]
          ports: [{name: dds-discovery, containerPort: 11811, protocol: UDP}]
          resources: {requests: {cpu: 100m, memory: 64Mi}, limits: {memory: 256Mi}}
---
apiVersion: v1
kind: Service
metadata:
  name: mtq-discovery
  labels: {app.kubernetes.io/part-of: mtqwale}
spec:
  selector: {app.kubernetes.io/component: discovery}
  ports: [{name: dds-discovery, port: 11811, targetPort: 11811, protocol: UDP}]
---
# The replay server: a StatefulSet of one, its WAL (and so every stored
# transition) on its volume; a restarted pod recovers from it.
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: mtq-replay
  labels: {app.kubernetes.io/part-of: mtqwale, app.kubernetes.io/component: replay}
spec:
  serviceName: mtq-replay
  replicas: 1
  selector: {matchLabels: {app.kubernetes.io/component: replay}}
  template:
    metadata:
      labels: {app.kubernetes.io/part-of: mtqwale, app.kubernetes.io/component: replay}
    spec:
      securityContext: {runAsNonRoot: true, runAsUser: 10001, runAsGroup: 10001, seccompProfile: {type: RuntimeDefault}}
      containers:
        - name: replay
          image: mtqwale:latest
          securityContext: {allowPrivilegeEscalation: false, readOnlyRootFilesystem: true, capabilities: {drop: [ALL]}}
          args: ["replay"]
          env: [{name: MTQ_ID, value: "0"}]
          volumeMounts:
            - {name: config, mountPath: /etc/mtqwale}
            - {name: tmp, mountPath: /tmp}
            - {name: run, mountPath: /var/lib/mtqwale/run}
          readinessProbe:
            exec: {command: ["/opt/mtqwale/deploy/container/entrypoint.sh", "probe", "replay"]}
            periodSeconds: 10
            timeoutSeconds: 8
          livenessProbe:
            exec: {command: ["/opt/mtqwale/deploy/container/entrypoint.sh", "probe", "replay"]}
            initialDelaySeconds: 120  # the demo table is recorded at the first start
            periodSeconds: 20
            timeoutSeconds: 8
            failureThreshold: 6
          resources: {requests: {cpu: 500m, memory: 2Gi}, limits: {memory: 6Gi}}
      volumes: [{name: config, configMap: {name: mtq-config}}, {name: tmp, emptyDir: {}}]
  volumeClaimTemplates:
    - metadata: {name: run}
      spec: {accessModes: [ReadWriteOnce], resources: {requests: {storage: 20Gi}}}
---
# The learner: a StatefulSet of one, its checkpoints on its volume; a killed
# pod resumes from the newest.
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: mtq-learner
  labels: {app.kubernetes.io/part-of: mtqwale, app.kubernetes.io/component: learner}
spec:
  serviceName: mtq-learner
  replicas: 1
  selector: {matchLabels: {app.kubernetes.io/component: learner}}
  template:
    metadata:
      labels: {app.kubernetes.io/part-of: mtqwale, app.kubernetes.io/component: learner}
    spec:
      securityContext: {runAsNonRoot: true, runAsUser: 10001, runAsGroup: 10001, seccompProfile: {type: RuntimeDefault}}
      containers:
        - name: learner
          image: mtqwale:latest
          securityContext: {allowPrivilegeEscalation: false, readOnlyRootFilesystem: true, capabilities: {drop: [ALL]}}
          args: ["learner"]
          env: [{name: MTQ_ID, value: "0"}]
          volumeMounts:
            - {name: config, mountPath: /etc/mtqwale}
            - {name: tmp, mountPath: /tmp}
            - {name: run, mountPath: /var/lib/mtqwale/run}
          readinessProbe:
            exec: {command: ["/opt/mtqwale/deploy/container/entrypoint.sh", "probe", "learner"]}
            periodSeconds: 10
            timeoutSeconds: 8
          livenessProbe:
            exec: {command: ["/opt/mtqwale/deploy/container/entrypoint.sh", "probe", "learner"]}
            initialDelaySeconds: 60
            periodSeconds: 20
            timeoutSeconds: 8
            failureThreshold: 6
          resources: {requests: {cpu: "1", memory: 1Gi}, limits: {memory: 4Gi}}
      volumes: [{name: config, configMap: {name: mtq-config}}, {name: tmp, emptyDir: {}}]
  volumeClaimTemplates:
    - metadata: {name: run}
      spec: {accessModes: [ReadWriteOnce], resources: {requests: {storage: 5Gi}}}
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: mtq-discriminator
  labels: {app.kubernetes.io/part-of: mtqwale, app.kubernetes.io/component: discriminator}
spec:
  replicas: 1
  selector: {matchLabels: {app.kubernetes.io/component: discriminator}}
  template:
    metadata:
      labels: {app.kubernetes.io/part-of: mtqwale, app.kubernetes.io/component: discriminator}
    spec:
      securityContext: {runAsNonRoot: true, runAsUser: 10001, runAsGroup: 10001, seccompProfile: {type: RuntimeDefault}}
      containers:
        - name: discriminator
          image: mtqwale:latest
          securityContext: {allowPrivilegeEscalation: false, readOnlyRootFilesystem: true, capabilities: {drop: [ALL]}}
          args: ["discriminator"]
          env: [{name: MTQ_ID, value: "0"}]
          volumeMounts:
            - {name: config, mountPath: /etc/mtqwale}
            - {name: tmp, mountPath: /tmp}
            - {name: run, mountPath: /var/lib/mtqwale/run}  # logs and metrics; nothing to keep
          readinessProbe:
            exec:
              command: ["/opt/mtqwale/deploy/container/entrypoint.sh", "probe", "discriminator"]
            periodSeconds: 10
            timeoutSeconds: 8
          resources: {requests: {cpu: 250m, memory: 512Mi}, limits: {memory: 2Gi}}
      volumes:
        - {name: config, configMap: {name: mtq-config}}
        - {name: tmp, emptyDir: {}}
        - {name: run, emptyDir: {}}
---
# The actors: a StatefulSet, not a Deployment, because an actor needs a
# cluster-unique id that survives its restarts (pod mtq-actor-3 is actor 3,
# MTQ_ID_FROM_HOSTNAME) and its own volume for its durable batch log, so that
# a restarted actor resends what the replay server had not acknowledged.
# The replica count is the scaling knob: kubectl scale statefulset mtq-actor --replicas=8.
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: mtq-actor
  labels: {app.kubernetes.io/part-of: mtqwale, app.kubernetes.io/component: actor}
spec:
  serviceName: mtq-actor
  replicas: 2
  podManagementPolicy: Parallel  # actors need no order
  selector: {matchLabels: {app.kubernetes.io/component: actor}}
  template:
    metadata:
      labels: {app.kubernetes.io/part-of: mtqwale, app.kubernetes.io/component: actor}
    spec:
      terminationGracePeriodSeconds: 30  # SIGTERM: the actor drains its batches first
      securityContext: {runAsNonRoot: true, runAsUser: 10001, runAsGroup: 10001, seccompProfile: {type: RuntimeDefault}}
      containers:
        - name: actor
          image: mtqwale:latest
          securityContext: {allowPrivilegeEscalation: false, readOnlyRootFilesystem: true, capabilities: {drop: [ALL]}}
          args: ["actor"]
          env: [{name: MTQ_ID_FROM_HOSTNAME, value: "1"}]
          volumeMounts:
            - {name: config, mountPath: /etc/mtqwale}
            - {name: tmp, mountPath: /tmp}
            - {name: run, mountPath: /var/lib/mtqwale/run}
          readinessProbe:
            exec: {command: ["/opt/mtqwale/deploy/container/entrypoint.sh", "probe", "actor"]}
            periodSeconds: 10
            timeoutSeconds: 8
          livenessProbe:
            exec: {command: ["/opt/mtqwale/deploy/container/entrypoint.sh", "probe", "actor"]}
            initialDelaySeconds: 60
            periodSeconds: 20
            timeoutSeconds: 8
            failureThreshold: 6
          resources: {requests: {cpu: "1", memory: 512Mi}, limits: {memory: 2Gi}}
      volumes: [{name: config, configMap: {name: mtq-config}}, {name: tmp, emptyDir: {}}]
  volumeClaimTemplates:
    - metadata: {name: run}
      spec: {accessModes: [ReadWriteOnce], resources: {requests: {storage: 1Gi}}}
---
# The prior export: asks the replay server to write its tables as a prior
# dataset into its run folder (data/prior.mtqd on the replay's volume).
apiVersion: batch/v1
kind: Job
metadata:
  name: mtq-export-prior
  labels: {app.kubernetes.io/part-of: mtqwale, app.kubernetes.io/component: export-prior}
spec:
  backoffLimit: 3
  template:
    metadata:
      labels: {app.kubernetes.io/part-of: mtqwale, app.kubernetes.io/component: export-prior}
    spec:
      restartPolicy: OnFailure
      securityContext: {runAsNonRoot: true, runAsUser: 10001, runAsGroup: 10001, seccompProfile: {type: RuntimeDefault}}
      containers:
        - name: export
          image: mtqwale:latest
          securityContext: {allowPrivilegeEscalation: false, readOnlyRootFilesystem: true, capabilities: {drop: [ALL]}}
          args: ["prior-export", "data/prior.mtqd"]
          volumeMounts: [{name: config, mountPath: /etc/mtqwale}, {name: tmp, mountPath: /tmp}]
      volumes: [{name: config, configMap: {name: mtq-config}}, {name: tmp, emptyDir: {}}]
---
# Only the run's own pods reach each other (DDS's UDP ports, the discovery
# server) and the cluster's DNS: no other pod of the cluster network reaches
# a port of them, with security on or off.
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: mtq-only-the-run
  labels: {app.kubernetes.io/part-of: mtqwale}
spec:
  podSelector: {matchLabels: {app.kubernetes.io/part-of: mtqwale}}
  policyTypes: [Ingress, Egress]
  ingress:
    - from: [{podSelector: {matchLabels: {app.kubernetes.io/part-of: mtqwale}}}]
  egress:
    - to: [{podSelector: {matchLabels: {app.kubernetes.io/part-of: mtqwale}}}]
    - ports: [{port: 53, protocol: UDP}, {port: 53, protocol: TCP}]  # DNS: the Services' names
