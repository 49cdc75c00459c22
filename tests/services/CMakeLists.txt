# per-service tests are added by their issues
