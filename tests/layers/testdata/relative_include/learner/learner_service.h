// The service header the actor must not include.
