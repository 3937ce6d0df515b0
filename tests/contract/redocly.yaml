# The linter's settings for proto/openapi.yaml: Redocly's recommended rules,
# every one an error. The operations that answer no client error (health,
# readiness, metrics, this document, the viewer: no parameters, no body, no
# key) are exempt from operation-4xx-response in .redocly.lint-ignore.yaml.
extends:
  - recommended-strict
