namespace ClumsyCore;

/// <summary>
/// One reason why a configuration was refused.
/// </summary>
/// <param name="Key">
/// The configuration key the problem concerns, spelled as it appeared in the input (for example
/// <c>DriveTaskInterval</c>, or an unknown key such as <c>drivetaskinterval</c>); an empty string for
/// problems that concern the whole input (file not found, too large, malformed JSON, root not an object).
/// </param>
/// <param name="Message">
/// A human-readable description of the problem, including the value found and the allowed range.
/// </param>
public sealed record ConfigurationProblem(string Key, string Message);
