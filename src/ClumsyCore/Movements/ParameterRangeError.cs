namespace ClumsyCore;

/// <summary>A parameter refused by <see cref="ParameterRange"/>: which, its value, the range allowed and what is wrong.</summary>
/// <param name="Parameter">The parameter (for example <c>basespeed</c>, or <c>wheelbase</c> when the pilot's was refused), or null when the problem concerns the whole.</param>
/// <param name="Value">The value refused, or null when the problem is not one value's.</param>
/// <param name="Min">The least value allowed, when the range is an interval.</param>
/// <param name="Max">The largest value allowed, when the range is an interval.</param>
/// <param name="Problem">What is wrong, as the exception's message says it but without the final full stop.</param>
internal sealed record ParameterRangeError(string? Parameter, double? Value, double? Min, double? Max, string Problem);
