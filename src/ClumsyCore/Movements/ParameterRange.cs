using System.Diagnostics.CodeAnalysis;
using System.Globalization;

namespace ClumsyCore;

/// <summary>
/// The one range check of movement and condition parameters. A refused parameter is thrown as the plain
/// <see cref="ArgumentOutOfRangeException"/> (or <see cref="ArgumentException"/>) the movements have always
/// thrown, with the same message and <see cref="ArgumentException.ParamName"/>, and carries a
/// <see cref="ParameterRangeError"/>: a reader of mission files takes the field and the problem from it
/// (<see cref="TryGet"/>) instead of taking the exception's message apart.
/// </summary>
internal static class ParameterRange
{
    private static readonly string s_dataKey = typeof(ParameterRangeError).FullName!;

    /// <summary>Throws when <paramref name="value"/> is NaN or infinite.</summary>
    /// <param name="value">The value.</param>
    /// <param name="owner">The movement's type name, for the message.</param>
    /// <param name="name">The parameter's name (<see cref="ArgumentException.ParamName"/>).</param>
    /// <param name="unit">Its unit, for the message.</param>
    /// <exception cref="ArgumentOutOfRangeException">The value is not finite.</exception>
    public static void RequireFinite(double value, string owner, string name, string unit)
    {
        if (!double.IsFinite(value))
        {
            throw OutOfRange(name, value, Invariant($"{owner}.{name} must be a finite number of {unit}; it is {value}"));
        }
    }

    /// <summary>Throws when <paramref name="value"/> is not within [<paramref name="min"/>, <paramref name="max"/>] (NaN included).</summary>
    /// <param name="value">The value.</param>
    /// <param name="owner">The movement's type name, for the message.</param>
    /// <param name="name">The parameter's name (<see cref="ArgumentException.ParamName"/>), perhaps with a note: "wheelbase (from the pilot)".</param>
    /// <param name="min">The least value allowed.</param>
    /// <param name="max">The largest value allowed.</param>
    /// <param name="unit">Its unit, for the message.</param>
    /// <param name="parameter">The parameter the value is for, when <paramref name="name"/> carries a note; by default <paramref name="name"/>.</param>
    /// <exception cref="ArgumentOutOfRangeException">The value is out of range; the message names the movement, the parameter and the range.</exception>
    public static void Require(double value, string owner, string name, double min, double max, string unit, string? parameter = null)
    {
        if (!(value >= min && value <= max))
        {
            throw OutOfRange(name, value, Invariant($"{owner}.{name} must be between {min} and {max} {unit}; it is {value}"), min, max, parameter);
        }
    }

    /// <summary>Throws when <paramref name="value"/> is not within [<paramref name="min"/>, <paramref name="max"/>] (NaN included), in the caller's words.</summary>
    /// <param name="value">The value.</param>
    /// <param name="name">The parameter's name (<see cref="ArgumentException.ParamName"/>).</param>
    /// <param name="min">The least value allowed.</param>
    /// <param name="max">The largest value allowed.</param>
    /// <param name="problem">The message, as a sentence without its final full stop.</param>
    /// <exception cref="ArgumentOutOfRangeException">The value is out of range.</exception>
    public static void Require(double value, string name, double min, double max, string problem)
    {
        if (!(value >= min && value <= max))
        {
            throw OutOfRange(name, value, problem, min, max);
        }
    }

    /// <summary>The exception for a value out of range.</summary>
    /// <param name="name">The parameter's name (<see cref="ArgumentException.ParamName"/>).</param>
    /// <param name="value">The value.</param>
    /// <param name="problem">The message, as a sentence without its final full stop.</param>
    /// <param name="min">The least value allowed, when the range is an interval.</param>
    /// <param name="max">The largest value allowed, when the range is an interval.</param>
    /// <param name="parameter">The parameter the value is for; by default <paramref name="name"/>.</param>
    /// <returns>The exception, to throw.</returns>
    public static ArgumentOutOfRangeException OutOfRange(string name, double value, string problem, double? min = null, double? max = null, string? parameter = null) =>
        Attach(new ArgumentOutOfRangeException(name, value, problem + "."), new(parameter ?? name, value, min, max, problem));

    /// <summary>The exception for a parameter refused for another reason than its range (two points that coincide, …).</summary>
    /// <param name="name">The parameter's name (<see cref="ArgumentException.ParamName"/>), or null when the problem concerns the whole.</param>
    /// <param name="problem">The message, as a sentence without its final full stop.</param>
    /// <returns>The exception, to throw.</returns>
    public static ArgumentException Invalid(string? name, string problem) =>
        Attach(new ArgumentException(problem + ".", name), new(name, null, null, null, problem));

    /// <summary>The structured error a refused parameter carries.</summary>
    /// <param name="ex">An exception thrown by a parameter check.</param>
    /// <param name="error">The error, when <paramref name="ex"/> was made here.</param>
    /// <returns>Whether it was.</returns>
    public static bool TryGet(Exception ex, [NotNullWhen(true)] out ParameterRangeError? error)
    {
        error = ex.Data[s_dataKey] as ParameterRangeError;
        return error is not null;
    }

    private static T Attach<T>(T ex, ParameterRangeError error)
        where T : Exception
    {
        ex.Data[s_dataKey] = error;
        return ex;
    }

    private static string Invariant(FormattableString s) => s.ToString(CultureInfo.InvariantCulture);
}
