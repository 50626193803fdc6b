# mtqwale on Kubernetes with DDS Security on: made by deploy/k8s/secure.py
# from mtqwale.yaml (edit that, then run the script). Before applying it:
#   launch/mtq security init sec actor:0 actor:1 replay:0 learner:0 discriminator:0
#   (more actors: deploy/k8s/secure.py --actors N, and their identities)
#   launch/mtq security secrets sec | kubectl apply -f -
#   kubectl apply -f deploy/k8s/mtqwale-secured.yaml
# deploy/k8s/README.md: the Secrets, the headless Services, scaling the actors.
apiVersion: v1
kind: ConfigMap
metadata:
  name: mtq-config
  labels:
    app.kubernetes.io/part-of: mtqwale
data:
  run.pbtxt: |
    # The demo's pretraining (deploy/configs/demo.pbtxt) as a Kubernetes cluster:
    # actors' ids come from their pods' ordinals, their tasks from env.tasks.
    run_id: "k8s"
    seed: 1
    dds {
      domain_id: 42
      participant_profile: "mtq_participant_udp"  # pods share no /dev/shm
      # Authenticated, access-controlled and encrypted (docs/security.md): the
      # certificates of the Secrets, assembled by the entry point.
      security { enabled: true dir: "/tmp/mtq-security" }
      # Unicast discovery to every workload's headless Service and this pod.
      discovery { mode: PEERS peers: "127.0.0.1" peers: "mtq-replay" peers: "mtq-learner" peers: "mtq-discriminator" peers: "mtq-actor" }
    }
    cluster {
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
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: mtq-replay
  labels:
    app.kubernetes.io/part-of: mtqwale
    app.kubernetes.io/component: replay
spec:
  serviceName: mtq-replay
  replicas: 1
  selector:
    matchLabels:
      app.kubernetes.io/component: replay
  template:
    metadata:
      labels:
        app.kubernetes.io/part-of: mtqwale
        app.kubernetes.io/component: replay
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
        fsGroup: 10001
        fsGroupChangePolicy: OnRootMismatch
      containers:
      - name: replay
        image: mtqwale:latest
        securityContext:
          allowPrivilegeEscalation: false
          readOnlyRootFilesystem: true
          capabilities:
            drop:
            - ALL
        args:
        - replay
        env:
        - name: MTQ_ID
          value: '0'
        volumeMounts:
        - name: config
          mountPath: /etc/mtqwale
        - name: tmp
          mountPath: /tmp
        - name: run
          mountPath: /var/lib/mtqwale/run
        - name: security
          mountPath: /etc/mtqwale/secrets/security
          readOnly: true
        - name: identity-replay-0
          mountPath: /etc/mtqwale/secrets/identity-replay-0
          readOnly: true
        - name: identity-probe
          mountPath: /etc/mtqwale/secrets/identity-probe
          readOnly: true
        readinessProbe:
          exec:
            command:
            - /opt/mtqwale/deploy/container/entrypoint.sh
            - probe
            - replay
          periodSeconds: 10
          timeoutSeconds: 8
        livenessProbe:
          exec:
            command:
            - /opt/mtqwale/deploy/container/entrypoint.sh
            - probe
            - replay
          initialDelaySeconds: 120
          periodSeconds: 20
          timeoutSeconds: 8
          failureThreshold: 6
        resources:
          requests:
            cpu: 500m
            memory: 2Gi
          limits:
            memory: 6Gi
      volumes:
      - name: config
        configMap:
          name: mtq-config
      - name: tmp
        emptyDir: {}
      - name: security
        secret:
          secretName: mtq-security
          defaultMode: 288
      - name: identity-replay-0
        secret:
          secretName: mtq-identity-replay-0
          defaultMode: 288
      - name: identity-probe
        secret:
          secretName: mtq-identity-probe
          defaultMode: 288
  volumeClaimTemplates:
  - metadata:
      name: run
    spec:
      accessModes:
      - ReadWriteOnce
      resources:
        requests:
          storage: 20Gi
---
apiVersion: v1
kind: Service
metadata:
  name: mtq-replay
  labels:
    app.kubernetes.io/part-of: mtqwale
spec:
  clusterIP: None
  publishNotReadyAddresses: true
  selector:
    app.kubernetes.io/component: replay
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: mtq-learner
  labels:
    app.kubernetes.io/part-of: mtqwale
    app.kubernetes.io/component: learner
spec:
  serviceName: mtq-learner
  replicas: 1
  selector:
    matchLabels:
      app.kubernetes.io/component: learner
  template:
    metadata:
      labels:
        app.kubernetes.io/part-of: mtqwale
        app.kubernetes.io/component: learner
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
        fsGroup: 10001
        fsGroupChangePolicy: OnRootMismatch
      containers:
      - name: learner
        image: mtqwale:latest
        securityContext:
          allowPrivilegeEscalation: false
          readOnlyRootFilesystem: true
          capabilities:
            drop:
            - ALL
        args:
        - learner
        env:
        - name: MTQ_ID
          value: '0'
        volumeMounts:
        - name: config
          mountPath: /etc/mtqwale
        - name: tmp
          mountPath: /tmp
        - name: run
          mountPath: /var/lib/mtqwale/run
        - name: security
          mountPath: /etc/mtqwale/secrets/security
          readOnly: true
        - name: identity-learner-0
          mountPath: /etc/mtqwale/secrets/identity-learner-0
          readOnly: true
        - name: identity-probe
          mountPath: /etc/mtqwale/secrets/identity-probe
          readOnly: true
        readinessProbe:
          exec:
            command:
            - /opt/mtqwale/deploy/container/entrypoint.sh
            - probe
            - learner
          periodSeconds: 10
          timeoutSeconds: 8
        livenessProbe:
          exec:
            command:
            - /opt/mtqwale/deploy/container/entrypoint.sh
            - probe
            - learner
          initialDelaySeconds: 60
          periodSeconds: 20
          timeoutSeconds: 8
          failureThreshold: 6
        resources:
          requests:
            cpu: '1'
            memory: 1Gi
          limits:
            memory: 4Gi
      volumes:
      - name: config
        configMap:
          name: mtq-config
      - name: tmp
        emptyDir: {}
      - name: security
        secret:
          secretName: mtq-security
          defaultMode: 288
      - name: identity-learner-0
        secret:
          secretName: mtq-identity-learner-0
          defaultMode: 288
      - name: identity-probe
        secret:
          secretName: mtq-identity-probe
          defaultMode: 288
  volumeClaimTemplates:
  - metadata:
      name: run
    spec:
      accessModes:
      - ReadWriteOnce
      resources:
        requests:
          storage: 5Gi
---
apiVersion: v1
kind: Service
metadata:
  name: mtq-learner
  labels:
    app.kubernetes.io/part-of: mtqwale
spec:
  clusterIP: None
  publishNotReadyAddresses: true
  selector:
    app.kubernetes.io/component: learner
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: mtq-discriminator
  labels:
    app.kubernetes.io/part-of: mtqwale
    app.kubernetes.io/component: discriminator
spec:
  replicas: 1
  selector:
    matchLabels:
      app.kubernetes.io/component: discriminator
  template:
    metadata:
      labels:
        app.kubernetes.io/part-of: mtqwale
        app.kubernetes.io/component: discriminator
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
        fsGroup: 10001
        fsGroupChangePolicy: OnRootMismatch
      containers:
      - name: discriminator
        image: mtqwale:latest
        securityContext:
          allowPrivilegeEscalation: false
          readOnlyRootFilesystem: true
          capabilities:
            drop:
            - ALL
        args:
        - discriminator
        env:
        - name: MTQ_ID
          value: '0'
        volumeMounts:
        - name: config
          mountPath: /etc/mtqwale
        - name: tmp
          mountPath: /tmp
        - name: run
          mountPath: /var/lib/mtqwale/run
        - name: security
          mountPath: /etc/mtqwale/secrets/security
          readOnly: true
        - name: identity-discriminator-0
          mountPath: /etc/mtqwale/secrets/identity-discriminator-0
          readOnly: true
        - name: identity-probe
          mountPath: /etc/mtqwale/secrets/identity-probe
          readOnly: true
        readinessProbe:
          exec:
            command:
            - /opt/mtqwale/deploy/container/entrypoint.sh
            - probe
            - discriminator
          periodSeconds: 10
          timeoutSeconds: 8
        resources:
          requests:
            cpu: 250m
            memory: 512Mi
          limits:
            memory: 2Gi
      volumes:
      - name: config
        configMap:
          name: mtq-config
      - name: tmp
        emptyDir: {}
      - name: run
        emptyDir: {}
      - name: security
        secret:
          secretName: mtq-security
          defaultMode: 288
      - name: identity-discriminator-0
        secret:
          secretName: mtq-identity-discriminator-0
          defaultMode: 288
      - name: identity-probe
        secret:
          secretName: mtq-identity-probe
          defaultMode: 288
---
apiVersion: v1
kind: Service
metadata:
  name: mtq-discriminator
  labels:
    app.kubernetes.io/part-of: mtqwale
spec:
  clusterIP: None
  publishNotReadyAddresses: true
  selector:
    app.kubernetes.io/component: discriminator
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: mtq-actor-0
  labels:
    app.kubernetes.io/part-of: mtqwale
    app.kubernetes.io/component: actor
spec:
  serviceName: mtq-actor
  replicas: 1
  podManagementPolicy: Parallel
  selector:
    matchLabels:
      app.kubernetes.io/component: actor
      mtqwale/actor: '0'
  template:
    metadata:
      labels:
        app.kubernetes.io/part-of: mtqwale
        app.kubernetes.io/component: actor
        mtqwale/actor: '0'
    spec:
      terminationGracePeriodSeconds: 30
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
        fsGroup: 10001
        fsGroupChangePolicy: OnRootMismatch
      containers:
      - name: actor
        image: mtqwale:latest
        securityContext:
          allowPrivilegeEscalation: false
          readOnlyRootFilesystem: true
          capabilities:
            drop:
            - ALL
        args:
        - actor
        env:
        - name: MTQ_ID
          value: '0'
        volumeMounts:
        - name: config
          mountPath: /etc/mtqwale
        - name: tmp
          mountPath: /tmp
        - name: run
          mountPath: /var/lib/mtqwale/run
        - name: security
          mountPath: /etc/mtqwale/secrets/security
          readOnly: true
        - name: identity-actor-0
          mountPath: /etc/mtqwale/secrets/identity-actor-0
          readOnly: true
        - name: identity-probe
          mountPath: /etc/mtqwale/secrets/identity-probe
          readOnly: true
        readinessProbe:
          exec:
            command:
            - /opt/mtqwale/deploy/container/entrypoint.sh
            - probe
            - actor
          periodSeconds: 10
          timeoutSeconds: 8
        livenessProbe:
          exec:
            command:
            - /opt/mtqwale/deploy/container/entrypoint.sh
            - probe
            - actor
          initialDelaySeconds: 60
          periodSeconds: 20
          timeoutSeconds: 8
          failureThreshold: 6
        resources:
          requests:
            cpu: '1'
            memory: 512Mi
          limits:
            memory: 2Gi
      volumes:
      - name: config
        configMap:
          name: mtq-config
      - name: tmp
        emptyDir: {}
      - name: security
        secret:
          secretName: mtq-security
          defaultMode: 288
      - name: identity-actor-0
        secret:
          secretName: mtq-identity-actor-0
          defaultMode: 288
      - name: identity-probe
        secret:
          secretName: mtq-identity-probe
          defaultMode: 288
  volumeClaimTemplates:
  - metadata:
      name: run
    spec:
      accessModes:
      - ReadWriteOnce
      resources:
        requests:
          storage: 1Gi
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: mtq-actor-1
  labels:
    app.kubernetes.io/part-of: mtqwale
    app.kubernetes.io/component: actor
spec:
  serviceName: mtq-actor
  replicas: 1
  podManagementPolicy: Parallel
  selector:
    matchLabels:
      app.kubernetes.io/component: actor
      mtqwale/actor: '1'
  template:
    metadata:
      labels:
        app.kubernetes.io/part-of: mtqwale
        app.kubernetes.io/component: actor
        mtqwale/actor: '1'
    spec:
      terminationGracePeriodSeconds: 30
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
        fsGroup: 10001
        fsGroupChangePolicy: OnRootMismatch
      containers:
      - name: actor
        image: mtqwale:latest
        securityContext:
          allowPrivilegeEscalation: false
          readOnlyRootFilesystem: true
          capabilities:
            drop:
            - ALL
        args:
        - actor
        env:
        - name: MTQ_ID
          value: '1'
        volumeMounts:
        - name: config
          mountPath: /etc/mtqwale
        - name: tmp
          mountPath: /tmp
        - name: run
          mountPath: /var/lib/mtqwale/run
        - name: security
          mountPath: /etc/mtqwale/secrets/security
          readOnly: true
        - name: identity-actor-1
          mountPath: /etc/mtqwale/secrets/identity-actor-1
          readOnly: true
        - name: identity-probe
          mountPath: /etc/mtqwale/secrets/identity-probe
          readOnly: true
        readinessProbe:
          exec:
            command:
            - /opt/mtqwale/deploy/container/entrypoint.sh
            - probe
            - actor
          periodSeconds: 10
          timeoutSeconds: 8
        livenessProbe:
          exec:
            command:
            - /opt/mtqwale/deploy/container/entrypoint.sh
            - probe
            - actor
          initialDelaySeconds: 60
          periodSeconds: 20
          timeoutSeconds: 8
          failureThreshold: 6
        resources:
          requests:
            cpu: '1'
            memory: 512Mi
          limits:
            memory: 2Gi
      volumes:
      - name: config
        configMap:
          name: mtq-config
      - name: tmp
        emptyDir: {}
      - name: security
        secret:
          secretName: mtq-security
          defaultMode: 288
      - name: identity-actor-1
        secret:
          secretName: mtq-identity-actor-1
          defaultMode: 288
      - name: identity-probe
        secret:
          secretName: mtq-identity-probe
          defaultMode: 288
  volumeClaimTemplates:
  - metadata:
      name: run
    spec:
      accessModes:
      - ReadWriteOnce
      resources:
        requests:
          storage: 1Gi
---
apiVersion: v1
kind: Service
metadata:
  name: mtq-actor
  labels:
    app.kubernetes.io/part-of: mtqwale
spec:
  clusterIP: None
  publishNotReadyAddresses: true
  selector:
    app.kubernetes.io/component: actor
---
apiVersion: batch/v1
kind: Job
metadata:
  name: mtq-export-prior
  labels:
    app.kubernetes.io/part-of: mtqwale
    app.kubernetes.io/component: export-prior
spec:
  backoffLimit: 3
  template:
    metadata:
      labels:
        app.kubernetes.io/part-of: mtqwale
        app.kubernetes.io/component: export-prior
    spec:
      restartPolicy: OnFailure
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
        fsGroup: 10001
        fsGroupChangePolicy: OnRootMismatch
      containers:
      - name: export
        image: mtqwale:latest
        securityContext:
          allowPrivilegeEscalation: false
          readOnlyRootFilesystem: true
          capabilities:
            drop:
            - ALL
        args:
        - prior-export
        - data/prior.mtqd
        volumeMounts:
        - name: config
          mountPath: /etc/mtqwale
        - name: tmp
          mountPath: /tmp
        - name: security
          mountPath: /etc/mtqwale/secrets/security
          readOnly: true
        - name: identity-operator
          mountPath: /etc/mtqwale/secrets/identity-operator
          readOnly: true
      volumes:
      - name: config
        configMap:
          name: mtq-config
      - name: tmp
        emptyDir: {}
      - name: security
        secret:
          secretName: mtq-security
          defaultMode: 288
      - name: identity-operator
        secret:
          secretName: mtq-identity-operator
          defaultMode: 288
---
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: mtq-only-the-run
  labels:
    app.kubernetes.io/part-of: mtqwale
spec:
  podSelector:
    matchLabels:
      app.kubernetes.io/part-of: mtqwale
  policyTypes:
  - Ingress
  - Egress
  ingress:
  - from:
    - podSelector:
        matchLabels:
          app.kubernetes.io/part-of: mtqwale
  egress:
  - to:
    - podSelector:
        matchLabels:
          app.kubernetes.io/part-of: mtqwale
  - ports:
    - port: 53
      protocol: UDP
    - port: 53
      protocol: TCP
