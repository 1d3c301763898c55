using System.Globalization;
using ClumsyCore;

namespace Clumsy.Sim;

/// <summary>The range checks of the test movements.</summary>
internal static class TestMovementChecks
{
    /// <summary>Throws unless <paramref name="value"/> is a speed within ±5000 mm/s.</summary>
    public static void Speed(double value, string name)
    {
        if (!(Math.Abs(value) <= SteeringLineFollowing.MaxBaseSpeed))
        {
            throw ParameterRange.OutOfRange(name, value, string.Create(CultureInfo.InvariantCulture, $"{name} must be a finite speed within ±{SteeringLineFollowing.MaxBaseSpeed} mm/s; it is {value}"));
        }
    }

    /// <summary>Throws unless <paramref name="value"/> is within [<paramref name="min"/>, <paramref name="max"/>] ms.</summary>
    public static void Range(double value, string name, double min, double max)
    {
        if (!(value >= min && value <= max))
        {
            throw ParameterRange.OutOfRange(name, value, string.Create(CultureInfo.InvariantCulture, $"{name} must be between {min} and {max} ms; it is {value}"), min, max);
        }
    }
}
