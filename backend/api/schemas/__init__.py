"""Request and response schemas, one module per resource. Request bodies are strict
(no type coercion, unknown fields refused) so a wrong type is a 422, never a guess."""
