using System.Globalization;

namespace Clumsy.Sim;

/// <summary>A round obstacle in the simulated world.</summary>
/// <param name="Name">A name for logs and plots; not empty.</param>
/// <param name="X">Centre, X, mm; finite.</param>
/// <param name="Y">Centre, Y, mm; finite.</param>
/// <param name="Radius">mm; finite and positive.</param>
/// <remarks>Every value is checked when it is set (in the constructor and in <c>with</c> expressions).</remarks>
public sealed record Obstacle(string Name, double X, double Y, double Radius)
{
    private readonly string _name = RequireName(Name);
    private readonly double _x = RequireFinite(X, nameof(X));
    private readonly double _y = RequireFinite(Y, nameof(Y));
    private readonly double _radius = RequireRadius(Radius, nameof(Radius));

    /// <summary>A name for logs and plots; not empty.</summary>
    /// <exception cref="ArgumentException">Null or white space.</exception>
    public string Name
    {
        get => _name;
        init => _name = RequireName(value);
    }

    /// <summary>Centre, X, mm; finite.</summary>
    /// <exception cref="ArgumentOutOfRangeException">NaN or infinite.</exception>
    public double X
    {
        get => _x;
        init => _x = RequireFinite(value, nameof(X));
    }

    /// <summary>Centre, Y, mm; finite.</summary>
    /// <exception cref="ArgumentOutOfRangeException">NaN or infinite.</exception>
    public double Y
    {
        get => _y;
        init => _y = RequireFinite(value, nameof(Y));
    }

    /// <summary>Radius, mm; finite and positive.</summary>
    /// <exception cref="ArgumentOutOfRangeException">Not a finite positive number.</exception>
    public double Radius
    {
        get => _radius;
        init => _radius = RequireRadius(value, nameof(Radius));
    }

    private static string RequireName(string name)
    {
        ArgumentException.ThrowIfNullOrWhiteSpace(name, nameof(Name));
        return name;
    }

    private static double RequireFinite(double value, string name) =>
        double.IsFinite(value)
            ? value
            : throw new ArgumentOutOfRangeException(name, value, string.Create(CultureInfo.InvariantCulture, $"Obstacle.{name} must be a finite number of mm; it is {value}."));

    private static double RequireRadius(double value, string name) =>
        double.IsFinite(value) && value > 0
            ? value
            : throw new ArgumentOutOfRangeException(name, value, string.Create(CultureInfo.InvariantCulture, $"Obstacle.{name} must be a finite positive number of mm; it is {value}."));
}
